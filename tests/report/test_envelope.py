"""The long runs' figures are drawn from thinned series: a line through each bin's least and
greatest sample covers the pixels of the whole series."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from polishbot.report.figures import DPI, distinct_cells, envelope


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


def test_distinct_cells_keep_every_kind_in_every_cell() -> None:
    rng = np.random.default_rng(6)
    n = 300_000
    x, y = rng.normal(size=n), rng.normal(size=n)
    kinds = np.where(rng.uniform(size=n) < 0.5, "pid", "hold")
    kinds[123_456] = "p"  # a mode seen once
    x[200_000], y[200_000] = 40.0, -30.0  # a transient far out
    keep = distinct_cells(x, y, kinds, cells=100)
    assert np.all(np.diff(keep) > 0) and keep[-1] == n - 1
    assert 123_456 in keep and 200_000 in keep
    assert len(keep) < 2 * 100 * 100 + 2

    # Every occupied (kind, cell) has a sample kept.
    def cells(idx: np.ndarray) -> set[tuple[str, int, int]]:
        cx = np.floor((x[idx] - x.min()) / (x.max() - x.min()) * 99).astype(int)
        cy = np.floor((y[idx] - y.min()) / (y.max() - y.min()) * 99).astype(int)
        return set(zip(kinds[idx].tolist(), cx.tolist(), cy.tolist(), strict=True))

    assert cells(keep) == cells(np.arange(n))
