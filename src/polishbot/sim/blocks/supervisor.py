"""The supervisor: the machine's safety monitor, checked every control sample.

Limits (``[supervisor]``; SI): the contact force (default 2 × F_d), the tool's penetration into
the wall, the tool-angle error (the tool axis against the wall's normal where it touches, which a
force sensor sees as the direction of the contact force), the joints within their ranges (less a
margin) and the tool centre within the workspace envelope, and the contact lost for longer than
``contact_loss_s`` once the polishing has touched.

The force trips at its limit, or above ``guard`` × the limit (85 %) when its rise over the last
``horizon`` (10 ms, the retract's first relief) would carry it past the limit within another
``horizon``: a force heading for the limit is stopped before it, a fast but bounded rise (a
knuckle at speed) is not. A violation is reported once, as what, when and where; the loop then
retracts the tool along the normal within the actuator limits and stops the job. The checks are
a function of plain floats (:func:`supervise`) that the interpreter runs as the reference and
numba compiles for the job.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numba.extending import register_jitable

from polishbot import units

__all__ = ["AbortReason", "Supervisor", "SupervisorLimits", "supervise"]


@dataclass(frozen=True)
class SupervisorLimits:
    """The limits the supervisor enforces (SI; a limit of inf is off)."""

    force_max: float
    penetration_max: float
    tool_angle_max: float
    contact_loss_s: float
    joint_ranges: tuple[tuple[float, float], tuple[float, float], tuple[float, float]]
    joint_margin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    workspace_x: tuple[float, float] = (-math.inf, math.inf)
    workspace_y: tuple[float, float] = (-math.inf, math.inf)
    approach_timeout_s: float = math.inf
    horizon: float = 0.01
    guard: float = 0.85
    dt: float = 1e-3


@dataclass(frozen=True)
class AbortReason:
    """Why the supervisor stopped the job: the limit (``what``), a sentence, the time [s] and the
    tool centre (x, y) [m] and path arc length s [m] when it happened."""

    what: str
    message: str
    t: float
    x: float
    y: float
    s: float

    def as_dict(self) -> dict[str, object]:
        """Return the reason as the summary's ``abort_reason`` (mm at this edge)."""
        return {
            "what": self.what,
            "message": self.message,
            "t_s": self.t,
            "x_mm": units.m_to_mm(self.x),
            "y_mm": units.m_to_mm(self.y),
            "s_mm": units.m_to_mm(self.s),
        }


#: The violations by the code :func:`supervise` returns (0: none; the joint limit's code is 4 + the
#: joint's index).
CODES = {1: "force", 2: "penetration", 3: "tool_angle", 7: "workspace", 8: "no_contact", 9: "contact_lost"}
#: The phases by the code :func:`supervise` takes (1: any other, checked as neither approach nor
#: polish).
PHASE_CODES = {"approach": 0, "polish": 2, "retract": 3}
_JOINTS = ("d1", "theta2", "theta3")


@register_jitable
def supervise(
    lim: Any, hist: Any, st: Any, t: float, phase: int, q1: float, q2: float, q3: float, fn: float,
    penetration: float, angle_error: float, cx: float, cy: float, touched: bool, phase_time: float,
) -> tuple[int, float]:  # fmt: skip
    """Return (the violation's code, the force's rise [N/s]) at this sample: :class:`Supervisor`'s
    checks on plain floats, the interpreter's run of them the reference, numba's the compiled.

    ``lim``: force_max, penetration_max, tool_angle_max, contact_loss_s, the joints' ranges (d1,
    θ2, θ3; low, high), their margins, the workspace (x low, high; y low, high),
    approach_timeout_s, horizon, guard, dt. ``hist``: the last forces, a ring of
    round(horizon/dt) slots; ``st`` (changed in place): the force's peak, when the contact was
    lost (NaN: not lost), whether a violation was reported (1.0), the forces held, the ring's
    oldest slot. ``phase``: 0 approach, 2 polish (the landing too), 3 retract. Lists or tuples
    where the interpreter runs it, arrays where numba does.
    """
    st[0] = max(st[0], fn)
    size = len(hist)
    held = int(st[3])
    head = int(st[4])
    rise = 0.0
    if held > 0:
        oldest = hist[head] if held == size else hist[0]
        rise = max(fn - oldest, 0.0) / (held * lim[20])
    if held < size:
        hist[held] = fn
        st[3] = held + 1
    else:
        hist[head] = fn
        st[4] = (head + 1) % size
    if st[2] != 0.0 or phase == 3:
        return 0, rise
    code = 0
    f_max, guard, horizon = lim[0], lim[19], lim[18]
    if fn > f_max or (fn > guard * f_max and fn + rise * horizon > f_max):
        code = 1
    elif penetration > lim[1]:
        code = 2
    elif fn > 0.0 and abs(angle_error) > lim[2]:
        code = 3
    elif not (lim[4] + lim[10] <= q1 <= lim[5] - lim[10]):
        code = 4
    elif not (lim[6] + lim[11] <= q2 <= lim[7] - lim[11]):
        code = 5
    elif not (lim[8] + lim[12] <= q3 <= lim[9] - lim[12]):
        code = 6
    elif not (lim[13] <= cx <= lim[14] and lim[15] <= cy <= lim[16]):
        code = 7
    elif phase == 0 and phase_time > lim[17]:
        code = 8
    elif phase == 2 and touched:
        if fn <= 0.0:
            if math.isnan(st[1]):
                st[1] = t
            elif t - st[1] > lim[3]:
                code = 9
        else:
            st[1] = math.nan
    if code != 0:
        st[2] = 1.0
    return code, rise


#: :func:`supervise` compiled (numba, cached).
_supervise_kernel = njit(cache=True, error_model="numpy")(supervise)


class Supervisor:
    """State of the monitor: the first violation, and the clock of a contact loss.

    ``compiled``: the checks (:func:`supervise`) run compiled (numba), else in the interpreter,
    their reference; the same verdicts."""

    def __init__(self, limits: SupervisorLimits, compiled: bool = False) -> None:
        self.limits = limits
        self.reason: AbortReason | None = None
        lim = limits
        (lo1, hi1), (lo2, hi2), (lo3, hi3) = lim.joint_ranges
        values = (
            lim.force_max, lim.penetration_max, lim.tool_angle_max, lim.contact_loss_s,
            lo1, hi1, lo2, hi2, lo3, hi3, *lim.joint_margin, *lim.workspace_x, *lim.workspace_y,
            lim.approach_timeout_s, lim.horizon, lim.guard, lim.dt,
        )  # fmt: skip
        size = max(1, round(lim.horizon / lim.dt))
        # numba dispatches arrays in a fraction of a list's time; the interpreter reads lists faster.
        state = [0.0, math.nan, 0.0, 0.0, 0.0]
        self._lim: Any = np.array(values) if compiled else values
        self._hist: Any = np.zeros(size) if compiled else [0.0] * size
        self._st: Any = np.array(state) if compiled else state
        self._check = _supervise_kernel if compiled else supervise

    @property
    def force_peak(self) -> float:
        """Return the largest contact force seen [N]."""
        return float(self._st[0])

    def step(
        self, t: float, phase: str, q: tuple[float, float, float], fn: float, penetration: float,
        tool_angle_error: float, cx: float, cy: float, s: float, touched: bool, phase_time: float,
    ) -> AbortReason | None:  # fmt: skip
        """Return the violation at this sample (once; None otherwise). ``phase`` is the loop's
        phase ("approach", "polish", "retract"), ``touched`` whether the polishing has had
        contact, ``phase_time`` how long the current phase has run [s]."""
        code, rise = self._check(
            self._lim, self._hist, self._st, t, PHASE_CODES.get(phase, 1), q[0], q[1], q[2], fn, penetration,
            tool_angle_error, cx, cy, touched, phase_time,
        )  # fmt: skip
        if code == 0:
            return None
        lost_since = float(self._st[1])  # unchanged by the sample that reports the loss
        self.reason = AbortReason(
            CODES.get(code, "joint_limit"),
            self._message(code, rise, q, fn, penetration, tool_angle_error, cx, cy, phase_time, lost_since),
            t, cx, cy, s,
        )  # fmt: skip
        return self.reason

    def _message(
        self, code: int, rise: float, q: tuple[float, float, float], fn: float, penetration: float,
        tool_angle_error: float, cx: float, cy: float, phase_time: float, lost_since: float,
    ) -> str:  # fmt: skip
        """Return the sentence of violation ``code``."""
        lim = self.limits
        if code == 1:
            return f"contact force {fn:.4g} N rising at {rise:.4g} N/s toward its limit {lim.force_max:.4g} N"
        if code == 2:
            return (
                f"the tool is {penetration * 1e3:.4g} mm into the wall, beyond "
                f"{lim.penetration_max * 1e3:.4g} mm"
            )
        if code == 3:
            return (
                f"the tool axis is {math.degrees(abs(tool_angle_error)):.4g}° off the wall's normal "
                f"(limit {math.degrees(lim.tool_angle_max):.4g}°)"
            )
        if code <= 6:  # 4, 5, 6: d1, θ2, θ3
            i = code - 4
            lo, hi = lim.joint_ranges[i]
            m = lim.joint_margin[i]
            return f"joint {_JOINTS[i]} = {q[i]:.6g} outside [{lo + m:.6g}, {hi - m:.6g}]"
        if code == 7:
            return f"the tool centre ({cx:.4g}, {cy:.4g}) m left the workspace"
        if code == 8:
            return f"no contact after {phase_time:.3g} s of approach: no wall where expected"
        return f"contact lost for more than {lim.contact_loss_s:.3g} s (since t = {lost_since:.4g} s)"
