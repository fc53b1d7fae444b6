"""Feed planning along a whole path, sections joined at speed (Fig. 6).

Each section gets a feed speed. The junction speeds are as high as the limits allow:

1. not above either neighbour's feed;
2. not above the curvature bound v_j <= sqrt(a_jump / |κ⁺ − κ⁻|): at a joint the curvature
   jumps (line to arc), so the normal acceleration v²κ steps by v²|Δκ| at once; the step is
   kept within ``a_jump`` (default: amax). Within a section the normal acceleration v²|κ| is
   kept within amax by capping the section's feed at sqrt(amax / max|κ|);
3. reachable: a backward pass lowers v_j so that section j can still slow to v_{j+1} within
   its length, then a forward pass lowers v_{j+1} so that it can be reached from v_j. Ramps
   are reversible, so both use the same reachable-speed solve.

The path starts and ends at rest. See docs/planning.md for the derivation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field

from polishbot._model import FrozenModel
from polishbot.errors import ParameterError
from polishbot.geometry import CircularArc, Line, Path, Section
from polishbot.planning.scurve import (
    Array,
    SCurveProfile,
    plan_scurve,
    plan_trapezoid,
    reachable_speed,
)

__all__ = [
    "PathLimits",
    "PathPlan",
    "PathTrajectory",
    "compare_path_plans",
    "max_curvature",
    "plan_path",
]

Profile = Literal["scurve", "trapezoid"]
Junctions = Literal["blend", "stop"]


class PathLimits(FrozenModel):
    """Limits of the feed along a path, SI.

    Parameters
    ----------
    amax : float
        Tangential (and normal) acceleration limit [m/s²].
    jmax : float
        Tangential jerk limit [m/s³].
    a_jump : float, optional
        Largest step of the normal acceleration allowed at a joint where the curvature jumps
        [m/s²]; default amax.
    """

    amax: float = Field(gt=0, allow_inf_nan=False)
    jmax: float = Field(gt=0, allow_inf_nan=False)
    a_jump: float | None = Field(default=None, gt=0, allow_inf_nan=False)

    @property
    def jump_limit(self) -> float:
        """Return the normal-acceleration step allowed at a joint [m/s²]."""
        return self.amax if self.a_jump is None else self.a_jump


def max_curvature(section: Section, samples: int = 2001) -> float:
    """Return max |κ| over a section [1/m] (exact for lines and circles, sampled otherwise)."""
    if isinstance(section, Line):
        return 0.0
    if isinstance(section, CircularArc):
        return 1.0 / section.radius
    s = np.linspace(0.0, section.length, samples)
    return float(np.max(np.abs(section.curvature(s))))


@dataclass(frozen=True)
class PathTrajectory:
    """A timed trajectory sampled at a fixed rate (SI; every array has shape (n,) or (n, 2)).

    Attributes
    ----------
    t : time [s]; s : path arc length [m]; v : feed speed [m/s]; a : tangential acceleration
    [m/s²]; j : tangential jerk of the profile [m/s³] (zero within a trapezoid's phases);
    point : (x, y) [m]; tangent : unit tangent; section : section index (int).
    """

    t: Array
    s: Array
    v: Array
    a: Array
    j: Array
    point: Array
    tangent: Array
    section: npt.NDArray[np.intp]

    @property
    def sampled_jerk(self) -> Array:
        """Return the finite-difference jerk Δa/Δt of the samples [m/s³], shape (n − 1,)."""
        return np.diff(self.a) / np.diff(self.t)


@dataclass(frozen=True)
class PathPlan:
    """A planned path: the profile of each section and the junction speeds (SI)."""

    path: Path
    feeds: tuple[float, ...]
    limits: PathLimits
    profile_kind: Profile
    junctions: Junctions
    junction_speeds: tuple[float, ...]
    junction_bounds: tuple[float, ...]
    profiles: tuple[SCurveProfile, ...]

    @property
    def cycle_time(self) -> float:
        """Return the time to travel the whole path [s]."""
        return math.fsum(p.duration for p in self.profiles)

    @property
    def section_start_times(self) -> Array:
        """Return the start time of each section and the end time, shape (n + 1,) [s]."""
        return np.concatenate([[0.0], np.cumsum([p.duration for p in self.profiles])])

    def sample(self, dt: float = 1e-3, hold: float = 0.0) -> PathTrajectory:
        """Return the trajectory sampled every ``dt`` seconds (1 ms default).

        The samples are uniform, t_k = k·dt, through the first sample at or after the end of
        the motion plus ``hold`` seconds [s]; after the end the tool is held at rest at the
        path's end.
        """
        if not (math.isfinite(dt) and dt > 0.0):
            raise ParameterError("dt", dt, "must be finite and > 0")
        if not (math.isfinite(hold) and hold >= 0.0):
            raise ParameterError("hold", hold, "must be finite and >= 0 [s]")
        total = self.cycle_time
        n = math.ceil((total + hold) / dt - 1e-9) + 1
        t: Array = np.arange(n, dtype=np.float64) * dt
        starts = self.section_start_times
        sec = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.profiles) - 1)
        s = np.empty_like(t)
        v = np.empty_like(t)
        a = np.empty_like(t)
        j = np.empty_like(t)
        joint_s = self.path.joint_s
        for k, prof in enumerate(self.profiles):
            mask = sec == k
            if np.any(mask):
                ps, pv, pa, pj = prof.sample(t[mask] - starts[k])
                s[mask] = joint_s[k] + ps
                v[mask], a[mask], j[mask] = pv, pa, pj
        s = np.clip(s, 0.0, self.path.length).astype(np.float64)
        return PathTrajectory(t, s, v, a, j, self.path.point(s), self.path.tangent(s), sec)


def _check_feeds(path: Path, feeds: Any) -> tuple[float, ...]:
    try:
        values = tuple(float(f) for f in feeds)
    except TypeError:
        values = (float(feeds),) * len(path.sections)
    if len(values) != len(path.sections):
        raise ParameterError(
            "feeds", list(values), f"must hold one feed per section ({len(path.sections)} sections)"
        )
    for i, f in enumerate(values):
        if not (math.isfinite(f) and f > 0.0):
            raise ParameterError(f"feeds[{i}]", f, "must be finite and > 0 [m/s]")
    return values


def _junction_bounds(
    path: Path, feeds: tuple[float, ...], limits: PathLimits
) -> tuple[list[float], list[float]]:
    """Return (capped feeds, bound of each inner junction) from the feed and curvature limits."""
    caps = []
    for sec, f in zip(path.sections, feeds, strict=True):
        kmax = max_curvature(sec)
        caps.append(min(f, math.sqrt(limits.amax / kmax)) if kmax > 0.0 else f)
    bounds = [0.0]
    for i in range(len(path.sections) - 1):
        a, b = path.sections[i], path.sections[i + 1]
        dk = abs(float(b.curvature(0.0)) - float(a.curvature(a.length)))
        curv = math.sqrt(limits.jump_limit / dk) if dk > 0.0 else math.inf
        bounds.append(min(caps[i], caps[i + 1], curv))
    bounds.append(0.0)
    return caps, bounds


def plan_path(
    path: Path,
    feeds: Any,
    limits: PathLimits,
    *,
    profile: Profile = "scurve",
    junctions: Junctions = "blend",
) -> PathPlan:
    """Return the feed plan of ``path``: one profile per section, joined at speed.

    Parameters
    ----------
    path : Path
        The sections to travel, in order.
    feeds : sequence of float, or float
        Feed speed of each section [m/s] (one value is used for every section).
    limits : PathLimits
        Acceleration, jerk and junction limits.
    profile : {"scurve", "trapezoid"}
        Jerk-limited 7-phase profiles, or trapezoidal ones (unlimited jerk) for comparison.
    junctions : {"blend", "stop"}
        Join sections at the highest feasible speed, or stop at every junction (comparison).

    Raises
    ------
    ParameterError
        If the number of feeds differs from the number of sections, or a feed is not > 0.
    """
    if profile not in ("scurve", "trapezoid"):
        raise ParameterError("profile", profile, "must be 'scurve' or 'trapezoid'")
    if junctions not in ("blend", "stop"):
        raise ParameterError("junctions", junctions, "must be 'blend' or 'stop'")
    values = _check_feeds(path, feeds)
    caps, bounds = _junction_bounds(path, values, limits)
    lengths = [sec.length for sec in path.sections]
    jmax = limits.jmax if profile == "scurve" else math.inf
    v = list(bounds) if junctions == "blend" else [0.0] * len(bounds)
    n = len(lengths)
    for i in range(n - 1, 0, -1):  # backward: section i must slow from v[i] to v[i+1]
        v[i] = min(v[i], reachable_speed(v[i + 1], lengths[i], limits.amax, jmax, accelerate=True))
    for i in range(1, n):  # forward: v[i] must be reachable from v[i-1] over section i-1
        v[i] = min(v[i], reachable_speed(v[i - 1], lengths[i - 1], limits.amax, jmax, accelerate=True))
    profiles = []
    for i in range(n):
        v0, vf = v[i], v[i + 1]
        if profile == "scurve":
            profiles.append(plan_scurve(lengths[i], v0, vf, caps[i], limits.amax, limits.jmax))
        else:
            profiles.append(plan_trapezoid(lengths[i], v0, vf, caps[i], limits.amax))
    return PathPlan(
        path=path,
        feeds=values,
        limits=limits,
        profile_kind=profile,
        junctions=junctions,
        junction_speeds=tuple(v),
        junction_bounds=tuple(bounds),
        profiles=tuple(profiles),
    )


def compare_path_plans(
    path: Path, feeds: Any, limits: PathLimits, dt: float = 1e-3
) -> list[dict[str, float | str]]:
    """Return cycle time and peak jerk of the three plans: S-curve joined at speed, S-curve
    stopping at every junction, and trapezoidal joined at speed.

    The peak jerk is that of the trajectory sampled every ``dt`` [s] (max |Δa|/Δt): the
    trapezoid's steps of acceleration show as amax/dt.
    """
    rows: list[dict[str, float | str]] = []
    for name, kind, junc in (
        ("scurve", "scurve", "blend"),
        ("stop", "scurve", "stop"),
        ("trapezoid", "trapezoid", "blend"),
    ):
        plan = plan_path(path, feeds, limits, profile=kind, junctions=junc)  # type: ignore[arg-type]
        traj = plan.sample(dt)
        jerk = traj.sampled_jerk
        rows.append(
            {
                "planner": name,
                "cycle_time_s": plan.cycle_time,
                "peak_jerk_m_s3": float(np.max(np.abs(jerk))) if jerk.size else 0.0,
                "rms_jerk_m_s3": float(np.sqrt(np.mean(jerk**2))) if jerk.size else 0.0,
            }
        )
    return rows
