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
retracts the tool along the normal within the actuator limits and stops the job. Plain floats:
it runs at the control rate.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

__all__ = ["AbortReason", "Supervisor", "SupervisorLimits"]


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
            "x_mm": self.x * 1e3,
            "y_mm": self.y * 1e3,
            "s_mm": self.s * 1e3,
        }


class Supervisor:
    """State of the monitor: the first violation, and the clock of a contact loss."""

    def __init__(self, limits: SupervisorLimits) -> None:
        self.limits = limits
        self.reason: AbortReason | None = None
        self._lost_since: float | None = None
        self.force_peak = 0.0
        self._history: deque[float] = deque(maxlen=max(1, round(limits.horizon / limits.dt)))

    def step(
        self, t: float, phase: str, q: tuple[float, float, float], fn: float, penetration: float,
        tool_angle_error: float, cx: float, cy: float, s: float, touched: bool, phase_time: float,
    ) -> AbortReason | None:  # fmt: skip
        """Return the violation at this sample (once; None otherwise). ``phase`` is the loop's
        phase ("approach", "polish", "retract"), ``touched`` whether the polishing has had
        contact, ``phase_time`` how long the current phase has run [s]."""
        if fn > self.force_peak:
            self.force_peak = fn
        hist = self._history
        rise = max(fn - hist[0], 0.0) / (len(hist) * self.limits.dt) if hist else 0.0
        hist.append(fn)
        if self.reason is not None or phase == "retract":
            return None
        lim = self.limits

        def stop(what: str, message: str) -> AbortReason:
            self.reason = AbortReason(what, message, t, cx, cy, s)
            return self.reason

        if fn > lim.force_max or (fn > lim.guard * lim.force_max and fn + rise * lim.horizon > lim.force_max):
            return stop(
                "force",
                f"contact force {fn:.4g} N rising at {rise:.4g} N/s toward its limit {lim.force_max:.4g} N",
            )
        if penetration > lim.penetration_max:
            return stop(
                "penetration",
                f"the tool is {penetration * 1e3:.4g} mm into the wall, beyond "
                f"{lim.penetration_max * 1e3:.4g} mm",
            )
        if fn > 0.0 and abs(tool_angle_error) > lim.tool_angle_max:
            return stop(
                "tool_angle",
                f"the tool axis is {math.degrees(abs(tool_angle_error)):.4g}° off the wall's normal "
                f"(limit {math.degrees(lim.tool_angle_max):.4g}°)",
            )
        for i, (name, value) in enumerate(zip(("d1", "theta2", "theta3"), q, strict=True)):
            lo, hi = lim.joint_ranges[i]
            m = lim.joint_margin[i]
            if not (lo + m <= value <= hi - m):
                return stop("joint_limit", f"joint {name} = {value:.6g} outside [{lo + m:.6g}, {hi - m:.6g}]")
        if not (
            lim.workspace_x[0] <= cx <= lim.workspace_x[1] and lim.workspace_y[0] <= cy <= lim.workspace_y[1]
        ):
            return stop("workspace", f"the tool centre ({cx:.4g}, {cy:.4g}) m left the workspace")
        if phase == "approach" and phase_time > lim.approach_timeout_s:
            return stop(
                "no_contact", f"no contact after {phase_time:.3g} s of approach: no wall where expected"
            )
        if phase == "polish" and touched:
            if fn <= 0.0:
                if self._lost_since is None:
                    self._lost_since = t
                elif t - self._lost_since > lim.contact_loss_s:
                    return stop(
                        "contact_lost",
                        f"contact lost for more than {lim.contact_loss_s:.3g} s "
                        f"(since t = {self._lost_since:.4g} s)",
                    )
            else:
                self._lost_since = None
        return None
