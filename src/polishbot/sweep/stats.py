"""Statistics over a sweep's runs: per cell, each metric's n, mean, standard deviation and 95 %
confidence interval of the mean (Student's t); and a paired comparison of two cells on the same
seeds (the mean difference with its CI, the paired t-test and the Wilcoxon signed-rank test).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["CellStats", "Paired", "cell_stats", "numeric_columns", "paired", "summarize"]


@dataclass(frozen=True)
class CellStats:
    """One metric over one cell's runs: the count of finite values, mean, std (n − 1), and the
    95 % CI of the mean (equal to the mean when n = 1)."""

    n: int
    mean: float
    std: float
    ci_low: float
    ci_high: float


def summarize(values: Sequence[Any]) -> CellStats:
    """Return :class:`CellStats` of the finite numbers among ``values`` (n = 0: all NaN)."""
    from scipy import stats

    x = np.array([float(v) for v in values if _number(v) and math.isfinite(float(v))])
    n = len(x)
    if n == 0:
        return CellStats(0, math.nan, math.nan, math.nan, math.nan)
    mean = float(x.mean())
    if n == 1:
        return CellStats(1, mean, 0.0, mean, mean)
    std = float(x.std(ddof=1))
    half = float(stats.t.ppf(0.975, n - 1)) * std / math.sqrt(n)
    return CellStats(n, mean, std, mean - half, mean + half)


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def numeric_columns(rows: Sequence[dict[str, Any]], exclude: Sequence[str] = ()) -> list[str]:
    """Return the columns holding numbers in some row, in first-seen order, less ``exclude``."""
    seen: dict[str, None] = {}
    for row in rows:
        for k, v in row.items():
            if k not in exclude and _number(v):
                seen.setdefault(k, None)
    return list(seen)


def cell_stats(
    rows: Sequence[dict[str, Any]], axes: Sequence[str]
) -> list[tuple[tuple[Any, ...], dict[str, CellStats]]]:
    """Return, per cell (the axes' values, in first-seen order), every numeric metric's stats."""
    metrics = numeric_columns(rows, exclude=[*axes, "seed"])
    cells: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for row in rows:
        key = tuple(_hashable(row.get(a)) for a in axes)
        cells.setdefault(key, []).append(row)
    return [(cell, {m: summarize([r.get(m) for r in rs]) for m in metrics}) for cell, rs in cells.items()]


def _hashable(v: Any) -> Any:
    return tuple(_hashable(x) for x in v) if isinstance(v, list) else v


@dataclass(frozen=True)
class Paired:
    """A against B on the same seeds: the n pairs, the mean difference A − B with its 95 % CI,
    the paired t-test's and the Wilcoxon signed-rank test's two-sided p-values, and how many
    seeds A was lower on."""

    n: int
    mean_a: float
    mean_b: float
    mean_diff: float
    ci_low: float
    ci_high: float
    p_t: float
    p_wilcoxon: float
    a_lower: int

    @property
    def significant(self) -> bool:
        """Return whether the difference is significant at 5 % by both tests."""
        return self.p_t < 0.05 and self.p_wilcoxon < 0.05


def paired(a: dict[int, float], b: dict[int, float]) -> Paired:
    """Return the paired comparison of metric values by seed, over the seeds both hold with
    finite values."""
    from scipy import stats

    seeds = sorted(s for s in a.keys() & b.keys() if math.isfinite(a[s]) and math.isfinite(b[s]))
    xa = np.array([a[s] for s in seeds])
    xb = np.array([b[s] for s in seeds])
    if len(seeds) < 2:
        raise ValueError("a paired comparison needs at least two common seeds")
    d = xa - xb
    sd = summarize(d.tolist())
    p_t = float(stats.ttest_rel(xa, xb).pvalue) if np.any(d != d[0]) else (0.0 if d[0] != 0 else 1.0)
    p_w = float(stats.wilcoxon(xa, xb).pvalue) if np.any(d != 0) else 1.0
    return Paired(len(seeds), float(xa.mean()), float(xb.mean()), sd.mean, sd.ci_low, sd.ci_high,
                  p_t, p_w, int((d < 0).sum()))  # fmt: skip
