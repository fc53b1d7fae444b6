"""The spiral: the deputy body turns the shell while the arm feeds along the meridian, so that the
tool draws a helix on the inner surface, at constant surface speed as a lathe turns at G96.

The rotation: the deputy body's rate φ̇ follows the constant-surface-speed rate
ω*(s) = min(v_c / ρ(s), ω_max) (the G196 cap binds near the poles, where ρ is small) with its
acceleration within ±α_max and its jerk within ±j_max: a sampled jerk-limited follower, which
makes the S-curves of the paper's planner between speeds and joins them at speed as the
target moves (its step response is time-optimal within a sample of Ruckig's velocity
interface, ``tests/planning``). At the far end it brakes so as to come to rest there.

The feed is geared to the rotation, like a lathe's thread cutting: ṡ = p(s)·φ̇ / 2π, so the
helix advances by the pitch p(s) [m] per turn wherever the rotation is, in its ramps too; the
dwell per area stays right where the cap binds, since the feed slows with the rotation. The
feed's acceleration and jerk are the rotation's scaled by p / 2π (and by p' where the pitch
changes), far within the arm's.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numba import njit
from numba.extending import register_jitable

from polishbot.errors import ParameterError
from polishbot.geometry import Path
from polishbot.planning.path_planner import PathTrajectory

__all__ = ["SpiralLimits", "SpiralPlan", "Table", "plan_spiral", "spiral_samples"]

Array = npt.NDArray[np.float64]
#: The longest spiral, in control samples: the loop's log holds every sample (about 1.3 kB each
#: while it runs), so 5 million take some 7 GB.
MAX_SAMPLES = 5_000_000


@dataclass(frozen=True)
class Table:
    """A function of the arc length by its nodes: y(s) linearly interpolated on s (increasing),
    held at the ends beyond (``np.interp``). :func:`plan_spiral` given ρ and the pitch as tables
    plans in machine code; given other functions, in the interpreter."""

    s: Array
    y: Array

    def __post_init__(self) -> None:
        s = np.ascontiguousarray(self.s, dtype=np.float64)
        y = np.ascontiguousarray(self.y, dtype=np.float64)
        if s.ndim != 1 or s.shape != y.shape or len(s) < 1:
            raise ParameterError("table", f"{s.shape} and {y.shape}", "must be two 1-D arrays of one length")
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(y)) and np.all(np.diff(s) > 0.0)):
            raise ParameterError("table", "its nodes", "must be finite, s increasing")
        object.__setattr__(self, "s", s)
        object.__setattr__(self, "y", y)

    @classmethod
    def constant(cls, value: float) -> Table:
        """Return the table of a constant."""
        return cls(np.zeros(1), np.array([float(value)]))

    def __call__(self, s: float) -> float:
        return float(np.interp(s, self.s, self.y))

    def at(self, s: Array) -> Array:
        """Return y at every one of the arc lengths ``s`` (the same numbers as calls one by one)."""
        return np.interp(np.asarray(s, dtype=np.float64), self.s, self.y)


@dataclass(frozen=True)
class SpiralLimits:
    """The deputy body's rate ω_max [rad/s], acceleration α_max [rad/s²] and jerk j_max
    [rad/s³], and the arm's feed v_max [m/s], a_max [m/s²], j_max [m/s³] along the meridian."""

    rate: float
    accel: float
    jerk: float
    feed: float = math.inf
    feed_accel: float = math.inf
    feed_jerk: float = math.inf


@dataclass(frozen=True)
class SpiralPlan:
    """The spiral sampled every ``dt``: time t [s]; the shell's angle φ [rad], rate φ̇ [rad/s],
    acceleration φ̈ [rad/s²]; the arc length s [m] along the meridian and its feed ṡ [m/s],
    tangential acceleration [m/s²] and jerk [m/s³]; the pitch p [m] and the surface speed
    ρ·φ̇ [m/s] at each sample."""

    t: Array
    phi: Array
    rate: Array
    accel: Array
    s: Array
    feed: Array
    feed_accel: Array
    feed_jerk: Array
    pitch: Array
    surface_speed: Array

    @property
    def duration(self) -> float:
        """Return the spiral's time [s]."""
        return float(self.t[-1])

    @property
    def turns(self) -> float:
        """Return how many turns the shell makes."""
        return float(self.phi[-1] / (2.0 * math.pi))

    def trajectory(self, path: Path, hold: float = 0.0) -> PathTrajectory:
        """Return the arm's feed along ``path`` (the meridian the spiral was planned on) as a
        :class:`PathTrajectory` at the same samples, held ``hold`` [s] at the end."""
        dt = float(self.t[1] - self.t[0])
        extra = math.ceil(hold / dt - 1e-9) if hold > 0 else 0
        s = np.concatenate([self.s, np.full(extra, self.s[-1])])
        z = np.zeros(extra)
        v = np.concatenate([self.feed, z])
        a = np.concatenate([self.feed_accel, z])
        j = np.concatenate([self.feed_jerk, z])
        t = np.arange(len(s), dtype=np.float64) * dt
        s = np.clip(s, 0.0, path.length)
        section = np.clip(np.searchsorted(path.joint_s, s, side="right") - 1, 0, len(path.sections) - 1)
        return PathTrajectory(t, s, v, a, j, path.point(s), path.tangent(s), section)


@register_jitable
def _follow(
    w: float, acc: float, target: float, a_max: float, j_max: float, dt: float
) -> tuple[float, float, float]:
    """Return the rate [rad/s], acceleration [rad/s²] and the turn [rad] of one sample of the
    jerk-limited follower of ``target``: the acceleration aims at the braking curve
    √(2·j_max·|e|) (on which ramping it to zero at j_max lands on the target), taken one sample
    ahead and at most |e|/2dt (so that it neither overshoots nor chatters), within ±a_max; the
    jerk within ±j_max; the rate integrated by the trapezoid."""
    e = target - w - acc * dt
    want = math.copysign(min(math.sqrt(2.0 * j_max * abs(e)), a_max, abs(e) / (2.0 * dt)), e)
    acc_new = acc + min(max((want - acc) / dt, -j_max), j_max) * dt
    w_new = w + 0.5 * (acc + acc_new) * dt
    return w_new, acc_new, 0.5 * (w + w_new) * dt


def spiral_samples(
    length: float,
    rho: Callable[[float], float],
    pitch: Callable[[float], float],
    surface_speed: float,
    limits: SpiralLimits,
    dt: float = 1e-3,
    start: float = 0.0,
) -> float:
    """Return about how many control samples the spiral (:func:`plan_spiral`'s arguments) takes,
    from 64 probes along the meridian, before any planning; raise :class:`ParameterError` for a
    pitch that is not finite and positive, or a spiral longer than ``MAX_SAMPLES`` samples."""
    w_max = limits.rate
    two_pi = 2.0 * math.pi
    # A bound on the samples, before any work: the slowest feed is at the smallest pitch and rate.
    probe = np.linspace(start, length, 64)
    p_probe = np.array([pitch(float(x)) for x in probe])
    # A table's every node, not only the probes: between them it interpolates.
    checked = np.concatenate([p_probe, pitch.y]) if isinstance(pitch, Table) else p_probe
    if not (np.all(np.isfinite(checked)) and np.all(checked > 0.0)):
        raise ParameterError("pitch", float(checked.min()), "must be finite and > 0 along the meridian")
    w_probe = np.array([min(surface_speed / max(rho(float(x)), 1e-12), w_max) for x in probe])
    est = float(np.mean(two_pi / (p_probe * w_probe))) * (length - start) / dt
    if est > MAX_SAMPLES:
        raise ParameterError(
            "pitch",
            f"{float(p_probe.min()):.4g} m",
            f"the spiral would take about {est * dt:.4g} s in {est:.3g} samples (at most {MAX_SAMPLES:g})",
        )
    return est


def plan_spiral(
    length: float,
    rho: Callable[[float], float],
    pitch: Callable[[float], float],
    surface_speed: float,
    limits: SpiralLimits,
    dt: float = 1e-3,
    start: float = 0.0,
) -> SpiralPlan:
    """Return the spiral from arc length ``start`` to ``length`` [m] of the meridian.

    ``rho(s)`` is the wall's distance from the axis [m], ``pitch(s)`` the helix's advance per
    turn [m], ``surface_speed`` v_c [m/s]. Given both as :class:`Table`, the samples are computed
    in machine code (``_steps_kernel``), bit for bit as the interpreter's loop over any
    functions (``_steps``) computes them. Raises :class:`ParameterError` for a limit or speed
    that is not finite and positive, a pitch that is not, or a spiral longer than
    ``MAX_SAMPLES`` samples; the feed's own limits are checked on the result.
    """
    for name, value in (
        ("surface_speed", surface_speed), ("rate", limits.rate), ("accel", limits.accel),
        ("jerk", limits.jerk), ("dt", dt),
    ):  # fmt: skip
        if not (math.isfinite(value) and value > 0.0):
            raise ParameterError(name, value, "must be finite and > 0")
    if not (math.isfinite(length) and 0.0 <= start < length):
        raise ParameterError("start", start, f"must lie in [0, {length:g}) m")
    est = spiral_samples(length, rho, pitch, surface_speed, limits, dt, start)
    w_max, a_max, j_max = limits.rate, limits.accel, limits.jerk
    args = (length, surface_speed, w_max, a_max, j_max, dt, start)
    if isinstance(rho, Table) and isinstance(pitch, Table):
        cap = min(int(1.5 * est) + 10_000, MAX_SAMPLES + 1)
        out = np.empty((7, cap))
        n = _steps_kernel(*args, rho.s, rho.y, pitch.s, pitch.y, out)
        if n < 0:  # longer than the bound's estimate: the most allowed
            out = np.empty((7, MAX_SAMPLES + 1))
            n = _steps_kernel(*args, rho.s, rho.y, pitch.s, pitch.y, out)
        if n < 0:
            last = pitch(float(out[4, -1]))
            raise ParameterError("pitch", last, "the spiral does not end within the samples allowed")
        t, phi_a, w_a, acc_a, s_a, p_a, r_a = (np.ascontiguousarray(row[:n]) for row in out)
    else:
        t, phi_a, w_a, acc_a, s_a, p_a, r_a = _steps(*args, rho, pitch)
    feed = p_a * w_a / (2.0 * math.pi)
    feed_accel = np.gradient(feed, dt) if len(t) > 1 else np.zeros_like(t)
    feed_jerk = np.gradient(feed_accel, dt) if len(t) > 1 else np.zeros_like(t)
    plan = SpiralPlan(t, phi_a, w_a, acc_a, s_a, feed, feed_accel, feed_jerk, p_a, r_a * w_a)
    for name, value, bound in (
        ("feed", float(np.max(np.abs(feed))), limits.feed),
        ("feed_accel", float(np.max(np.abs(feed_accel))), limits.feed_accel),
        ("feed_jerk", float(np.max(np.abs(feed_jerk))), limits.feed_jerk),
    ):
        if value > bound * (1.0 + 1e-9):
            raise ParameterError(
                name, f"{value:.4g}", f"the spiral's {name} exceeds the arm's limit {bound:.4g}"
            )
    return plan


@register_jitable
def _advance(
    length: float, surface_speed: float, w_max: float, a_max: float, j_max: float, dt: float,
    phi: float, w: float, acc: float, s: float, braking: bool, p: float, r: float,
) -> tuple[float, float, float, float, bool]:  # fmt: skip
    """Return the spiral's next sample (φ, φ̇, φ̈, s, braking) from this one at pitch p and
    radius r: the one source of :func:`_steps` and :func:`_steps_kernel`."""
    two_pi = 2.0 * math.pi
    # Brake when the turn needed to stop (α to zero, then ω to zero at α_max, then α back)
    # carries the feed to the end.
    stop_turn = w * (w / a_max + a_max / j_max) * 0.5 + w * abs(acc) / a_max
    if not braking and s + p * stop_turn / two_pi >= length:
        braking = True
    target = 0.0 if braking else min(surface_speed / max(r, 1e-12), w_max)
    w, acc, dphi = _follow(w, acc, target, a_max, j_max, dt)
    return phi + dphi, w, acc, min(s + p * dphi / two_pi, length), braking


def _steps(
    length: float, surface_speed: float, w_max: float, a_max: float, j_max: float, dt: float,
    start: float, rho: Callable[[float], float], pitch: Callable[[float], float],
) -> tuple[Array, ...]:  # fmt: skip
    """Return the spiral's samples (t, φ, φ̇, φ̈, s, p, ρ), in the interpreter: the reference of
    :func:`_steps_kernel`."""
    t_l: list[float] = []
    phi_l: list[float] = []
    w_l: list[float] = []
    a_l: list[float] = []
    s_l: list[float] = []
    p_l: list[float] = []
    r_l: list[float] = []
    phi, w, acc, s = 0.0, 0.0, 0.0, start
    braking = False
    k = 0
    while True:
        p = pitch(s)
        r = rho(s)
        t_l.append(k * dt)
        phi_l.append(phi)
        w_l.append(w)
        a_l.append(acc)
        s_l.append(s)
        p_l.append(p)
        r_l.append(r)
        if braking and w <= 1e-12:
            break
        phi, w, acc, s, braking = _advance(
            length, surface_speed, w_max, a_max, j_max, dt, phi, w, acc, s, braking, p, r
        )
        k += 1
        if k > MAX_SAMPLES:
            raise ParameterError("pitch", p, "the spiral does not end within the samples allowed")
    return tuple(np.asarray(x, dtype=np.float64) for x in (t_l, phi_l, w_l, a_l, s_l, p_l, r_l))


@njit(cache=True, error_model="numpy")
def _steps_kernel(
    length: float, surface_speed: float, w_max: float, a_max: float, j_max: float, dt: float,
    start: float, rho_s: np.ndarray, rho_y: np.ndarray, pitch_s: np.ndarray, pitch_y: np.ndarray,
    out: np.ndarray,
) -> int:  # fmt: skip
    """:func:`_steps` in machine code, ρ and the pitch by their tables, into ``out`` (7, cap):
    return the samples written, or −1 if they would not fit."""
    cap = out.shape[1]
    phi, w, acc, s = 0.0, 0.0, 0.0, start
    braking = False
    k = 0
    while True:
        p = np.interp(s, pitch_s, pitch_y)
        r = np.interp(s, rho_s, rho_y)
        if k >= cap:
            return -1
        out[0, k], out[1, k], out[2, k], out[3, k] = k * dt, phi, w, acc
        out[4, k], out[5, k], out[6, k] = s, p, r
        if braking and w <= 1e-12:
            return k + 1
        phi, w, acc, s, braking = _advance(
            length, surface_speed, w_max, a_max, j_max, dt, phi, w, acc, s, braking, p, r
        )
        k += 1
