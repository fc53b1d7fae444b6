"""Material removal over the shell's inner surface: Preston's law, the tool's influence function
swept along the path the tool's footprint drew.

Preston's law: the depth removed at a point of the surface grows at k_p·p·|v_rel|, p the contact
pressure there [Pa], |v_rel| the tool's sliding speed over the surface [m/s] and k_p the
Preston coefficient [1/Pa = m²/N] of the pad, the abrasive and the material (``[tool]
preston_coefficient_1_Pa``).

The pressure under the tool is Hertz's over a disc of radius a (half the track's width,
``[coverage] footprint_width_m``): p(r) = p₀·√(1 − r²/a²), p₀ = 3F_n/(2πa²), so that it sums to
the normal force. A footprint moving at constant force along a straight line removes, at a
point w off the line, k_p·(3F_n/(4a))·(1 − w²/a²)·|v_rel|/|v_f| (|v_f| the footprint's speed over
the surface: the depth of one pass of a sliding pad does not depend on its speed). The sweep here
is exact for straight segments: along a segment of length L, the pressure's line integral at a
point (u along, w across) is (p₀/a)·[½(u√(c² − u²) + c² asin(u/c))] over u ∈ [u₀, u₁] clipped to
±c, c² = a² − w².

The surface is mapped by (s, φ): s the arc length along the drawing's meridian from the near
pole [m], φ the shell's angle about x [rad], periodic. Around each cell the surface is developed
flat, with lengths s along the meridian and ρ(s)·φ along the parallel (ρ the distance from the
axis), so a helix of constant pitch is a straight line there. Over the pole caps (ρ < a) the
development is poor and the removal is not judged there.

The sweep is one kernel (:func:`swept_depth_kernel`), compiled or interpreted; its oracle is a
numerical quadrature of the pressure along the path (tests/sim/test_removal.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from polishbot._jitmath import remainder
from polishbot._threads import pool
from polishbot.kernels import call, compiled_call, entry, kernel, signature

__all__ = ["RemovalGrid", "footprint_segments", "line_depth", "swept_depth", "swept_depth_kernel"]

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class RemovalGrid:
    """The removal map's cells: centres in s [m] and φ [rad] (φ uniform over [0, 2π)), and ρ [m]
    of the wall at each s centre."""

    s: Array
    phi: Array
    rho: Array

    @classmethod
    def regular(
        cls, length: float, rho_of_s: Callable[[Array], Array] | npt.ArrayLike, ds: float, dphi: float
    ) -> RemovalGrid:
        """Return cells of ``ds`` [m] over [0, length] and of ``dphi`` [rad] over [0, 2π);
        ``rho_of_s`` maps arc lengths to ρ [m] (a callable) or is ρ at the s centres."""
        n_s = max(1, math.ceil(length / ds - 1e-9))
        s = np.asarray((np.arange(n_s) + 0.5) * (length / n_s), dtype=np.float64)
        n_phi = max(1, round(2.0 * math.pi / dphi))
        phi = np.asarray((np.arange(n_phi) + 0.5) * (2.0 * math.pi / n_phi), dtype=np.float64)
        rho = np.asarray(rho_of_s(s) if callable(rho_of_s) else rho_of_s, dtype=np.float64)
        return cls(s, phi, rho)

    @property
    def shape(self) -> tuple[int, int]:
        """Return (cells along s, cells along φ)."""
        return len(self.s), len(self.phi)


def line_depth(w: Array, force: float, half_width: float, preston: float) -> Array:
    """Return the depth [m] that one straight pass at constant normal force ``force`` [N] removes
    at distances ``w`` [m] off its line (closed form; the pad's sliding speed equal to its
    footprint's): k_p·(3F/(4a))·(1 − w²/a²) for |w| < a."""
    a = half_width
    return np.asarray(preston * 3.0 * force / (4.0 * a) * np.clip(1.0 - (np.asarray(w) / a) ** 2, 0.0, None))


def footprint_segments(
    s: Array, phi: Array, work: Array, max_length: float, rho_of_s: npt.ArrayLike
) -> tuple[Array, Array, Array]:
    """Return the footprint's path merged into segments no longer than ``max_length`` [m] on
    the surface: the ends' (s [m], φ [rad]) and each segment's work Σ F_n·|v_rel|·dt [N·m].

    ``s``, ``phi`` are the footprint's centre at each sample, ``work`` each sample's
    F_n·|v_rel|·dt [N·m] (zero off the wall), ``rho_of_s`` ρ [m] at the samples.
    """
    s = np.asarray(s, dtype=np.float64)
    phi = np.asarray(phi, dtype=np.float64)
    work = np.asarray(work, dtype=np.float64)
    if len(s) < 2:
        return s.copy(), phi.copy(), np.zeros(0)
    rho = np.asarray(rho_of_s, dtype=np.float64)
    dphi = np.diff(phi)
    step = np.hypot(np.diff(s), 0.5 * (rho[1:] + rho[:-1]) * dphi)
    travelled = np.concatenate([[0.0], np.cumsum(step)])
    # Ends where the travel crosses a multiple of max_length, and never more than 1000 samples
    # apart (a footprint at rest still ends its segments, so that its dwell is placed).
    cut = np.flatnonzero(np.diff(np.floor(travelled / max_length)) > 0) + 1
    ends = np.unique(np.concatenate([[0], cut, np.arange(0, len(s), 1000), [len(s) - 1]]))
    seg_work = np.add.reduceat(work[:-1], ends[:-1]) if len(ends) > 1 else np.zeros(0)
    return s[ends], phi[ends], np.asarray(seg_work, dtype=np.float64)


#: The parts a long footprint path is swept in, on threads (fixed: the depth's sums, and so its
#: bits, do not depend on the cores), and the least segments a part: below, one sweep.
SWEEP_PARTS = 2
SWEEP_PART_SEGMENTS = 5000


def swept_depth(
    grid: RemovalGrid,
    s: Array,
    phi: Array,
    work: Array,
    half_width: float,
    preston: float,
    compiled: bool = True,
) -> Array:
    """Return the depth removed [m] in each cell of ``grid``, shape ``grid.shape``.

    The footprint moves along straight segments from (``s[i]``, ``phi[i]``) to
    (``s[i+1]``, ``phi[i+1]``) [m, rad] (φ unwrapped or not: each step is taken the short way
    round), doing ``work[i]`` = ∫ F_n·|v_rel| dt [N·m] on each; the work is spread uniformly
    along the segment (the depth at a point is k_p·∫ p·|v_rel| dt). A segment of no length places
    its work as a dwell, k_p·p(r)·work/F_n. ``compiled``: the kernel compiled (a long path in
    parts on threads), else in the interpreter; the same numbers.
    """
    a = float(half_width)
    s, phi, work = (np.ascontiguousarray(x, dtype=np.float64) for x in (s, phi, work))
    if len(s) != len(work) + 1 or len(phi) != len(s):
        raise ValueError(f"{len(s)} ends and {len(phi)} angles for {len(work)} segments")
    for name, values in (("s", s), ("phi", phi), ("work", work)):
        if not np.isfinite(values).all():
            bad = int(np.flatnonzero(~np.isfinite(values))[0])
            raise ValueError(f"{name}[{bad}] = {values[bad]} must be finite")
    if not (math.isfinite(a) and a > 0.0 and math.isfinite(preston) and preston >= 0.0):
        raise ValueError(f"half_width = {a} must be finite and > 0, preston = {preston} finite and >= 0")
    out = np.zeros(grid.shape)
    gs, gp, gr = (np.ascontiguousarray(x, dtype=np.float64) for x in (grid.s, grid.phi, grid.rho))
    n = len(work)
    if not compiled:
        call(swept_depth_kernel, gs, gp, gr, s, phi, work, a, float(preston), out, compiled=False)
        return out
    sweep_kernel = entry(swept_depth_kernel, signature(gs, gp, gr, s, phi, work, a, 0.0, out), nogil=True)
    if n < SWEEP_PART_SEGMENTS * SWEEP_PARTS:
        compiled_call(sweep_kernel, gs, gp, gr, s, phi, work, a, float(preston), out)
        return out
    # A long path in SWEEP_PARTS parts, each swept into its own map on a thread (the kernel frees
    # the GIL), the maps then summed in order: the same bits on any number of cores.
    ends = [n * k // SWEEP_PARTS for k in range(SWEEP_PARTS + 1)]
    maps = [out] + [np.zeros(grid.shape) for _ in range(SWEEP_PARTS - 1)]

    def sweep(k: int) -> None:
        i0, i1 = ends[k], ends[k + 1]
        part = (s[i0 : i1 + 1], phi[i0 : i1 + 1], work[i0:i1])
        sweep_kernel(gs, gp, gr, *part, a, float(preston), maps[k])

    list(pool().map(sweep, range(SWEEP_PARTS)))
    for part in maps[1:]:
        out += part
    return out


@kernel
def _pmod(x: float, y: float) -> float:
    """Return numpy's remainder of x by y > 0 (the sign of y)."""
    m = np.fmod(x, y)
    if m != 0.0 and m < 0.0:
        m += y
    return float(m)


@kernel
def antiderivative(u: float, c2: float) -> float:
    """Return ∫₀ᵘ √(c² − x²) dx for |u| ≤ c."""
    c = math.sqrt(c2)
    ratio = u / c if c > 0.0 else 0.0
    ratio = min(max(ratio, -1.0), 1.0)
    return 0.5 * (u * math.sqrt(max(c2 - u * u, 0.0)) + c2 * math.asin(ratio))


@kernel
def swept_depth_kernel(
    grid_s: np.ndarray, grid_phi: np.ndarray, grid_rho: np.ndarray, s: np.ndarray, phi: np.ndarray,
    work: np.ndarray, a: float, preston: float, out: np.ndarray,
) -> None:  # fmt: skip
    """Add to ``out`` (cells along s, along φ) the depth each segment of the footprint's path
    removes (see :func:`swept_depth`)."""
    n_s, n_phi = grid_s.shape[0], grid_phi.shape[0]
    two_pi = 2.0 * math.pi
    dphi_cell = two_pi / n_phi
    ds_cell = grid_s[1] - grid_s[0] if n_s > 1 else max(a, 1e-3)
    p_scale = preston * 3.0 / (2.0 * math.pi * a * a)
    seen = np.full(n_phi, -1)
    for i in range(work.shape[0]):
        if not work[i] > 0.0:
            continue
        s0, s1 = s[i], s[i + 1]
        p0 = phi[i]
        dp = remainder(phi[i + 1] - p0, two_pi)
        lo, hi = min(s0, s1) - a, max(s0, s1) + a
        r0 = max(0, math.floor(lo / ds_cell - 0.5))
        r1 = min(n_s, math.ceil(hi / ds_cell + 0.5))
        if r0 >= r1:
            continue
        rho_min = grid_rho[r0]
        for r in range(r0 + 1, r1):
            rho_min = min(rho_min, grid_rho[r])
        rho_min = max(rho_min, 1e-9)
        reach = (a / rho_min) + abs(dp)
        mid = p0 + 0.5 * dp
        if reach >= math.pi:
            c0, c1 = 0, n_phi - 1
        else:
            c0 = math.floor((mid - reach) / dphi_cell - 0.5)
            c1 = math.ceil((mid + reach) / dphi_cell + 0.5)
        w = work[i]
        for cc in range(c0, c1 + 1):
            col = cc % n_phi
            if seen[col] == i:  # a column reached twice round the circle counts once
                continue
            seen[col] = i
            dpc = _pmod(grid_phi[col] - p0 + math.pi, two_pi) - math.pi
            for r in range(r0, r1):
                rho = grid_rho[r]
                du_s = grid_s[r] - s0
                du_t = rho * dpc
                es, et = s1 - s0, rho * dp
                length = math.sqrt(es * es + et * et)
                moving = length > 1e-9
                safe = length if moving else 1.0
                ux, uy = es / safe, et / safe
                along = du_s * ux + du_t * uy
                cross = du_s * uy - du_t * ux
                c2 = a * a - cross * cross
                c2p = max(c2, 0.0)
                c = math.sqrt(c2p)
                u0 = min(max(-along, -c), c)
                u1 = min(max(length - along, -c), c)
                line = 0.0
                if moving and c2 > 0.0:
                    line = (antiderivative(u1, c2p) - antiderivative(u0, c2p)) / a / safe
                dwell = 0.0
                if not moving:
                    r2 = du_s * du_s + du_t * du_t
                    dwell = math.sqrt(min(max(1.0 - r2 / (a * a), 0.0), math.inf))
                out[r, col] += p_scale * w * line + p_scale * w * dwell
