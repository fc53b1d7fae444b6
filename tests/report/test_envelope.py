"""The long runs' figures are drawn from thinned series: a line through each bin's least and
greatest sample covers the pixels of the whole series."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from polishbot.report.figures import DPI, envelope, thinned


def _pixels(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    fig, ax = plt.subplots(figsize=(9, 3))
    ax.plot(x, y, lw=0.8)
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(-4.0, 4.0)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    plt.close(fig)
    return plt.imread(io.BytesIO(buf.getvalue()))


def test_the_envelope_keeps_each_bins_extremes_in_order() -> None:
    rng = np.random.default_rng(4)
    x = np.arange(1_000_003) * 1e-3
    y = np.cumsum(rng.normal(size=len(x))) * 1e-3 + rng.normal(size=len(x))
    y[500_000:500_010] = np.nan
    ex, ey = envelope(x, y, bins=1000)
    assert len(ex) <= 2 * 1000 + 2 and np.all(np.diff(ex) > 0)
    assert ex[0] == x[0] and ex[-1] == x[-1]
    assert np.nanmax(ey) == np.nanmax(y) and np.nanmin(ey) == np.nanmin(y)
    idx = np.searchsorted(x, ex)
    np.testing.assert_array_equal(ey, y[idx])  # samples of the series, not new values
    short_x, short_y = envelope(x[:4000], y[:4000], bins=1000)
    assert len(short_x) == len(short_y) == 4000


def test_a_long_series_looks_the_same_thinned() -> None:
    rng = np.random.default_rng(5)
    x = np.arange(600_000) * 1e-3
    y = np.sin(x) + 0.5 * rng.normal(size=len(x)) * (x > 300)
    full, thin = _pixels(x, y), _pixels(*envelope(x, y))
    differ = np.any(np.abs(full - thin) > 0.2, axis=-1)
    assert differ.mean() < 0.01


def test_thinned_keeps_at_most_the_most() -> None:
    for n in (0, 1, 99, 100, 101, 1_000_001):
        idx = thinned(n, 100)
        assert len(idx) <= 100 and (n == 0 or idx[0] == 0)
        assert len(idx) == min(n, 100) or n > 100
