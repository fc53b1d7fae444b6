"""The supervisor: the machine's safety monitor, checked every control sample.

It runs the registered limits (:func:`polishbot.plugins.limits`; polishbot's own in
:mod:`polishbot.sim.loop.limits`) in their order on the sample's inputs (:data:`INPUTS`) and
reports the first that trips, once, as what, when and where; the loop then retracts the tool
along the normal within the actuator limits and stops the job. Nothing trips in the retract or
after a violation (the limits still see every sample, with ``checking`` 0, to keep their
state). The supervisor keeps the largest contact force seen.

:func:`supervise` is the kernel the compiled loop runs; :class:`Supervisor` runs it from Python
(compiled, or in the interpreter) for the tests and the tools.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from polishbot import plugins, units
from polishbot.kernels import Fn, call, kernel
from polishbot.layout import Field, layout, new, spec, unpack

__all__ = ["INPUTS", "PHASE_CODES", "STATE", "AbortReason", "Supervisor", "SupervisorLimits", "supervise"]

#: What a limit sees each sample.
INPUTS = layout(
    "supervisor inputs",
    Field("t", "s", "the sample's time"),
    Field("dt", "s", "the control period"),
    Field("phase", "", "0 approach, 2 polish (the landing too), 3 retract, 1 any other", "i8"),
    Field("checking", "", "1: a violation now stops the job (0: the retract, or one was reported)", "bool"),
    Field("q", "m, rad, rad", "the joints (d1, θ2, θ3)", length=3),
    Field("qd", "m/s, rad/s, rad/s", "their rates", length=3),
    Field("fn", "N", "the contact's normal force (as the controller reads it)"),
    Field("contact", "", "the reading says contact: it is above the contact threshold", "bool"),
    Field("penetration", "m", "the tool's penetration into the wall"),
    Field("angle_error", "rad", "the tool axis against the contact's normal"),
    Field("cx", "m", "the tool centre, x"),
    Field("cy", "m", "the tool centre, y"),
    Field("s", "m", "the plan's arc length"),
    Field("touched", "", "the polishing has touched the wall", "bool"),
    Field("phase_time", "s", "how long the current phase has run"),
    Field(
        "gain_scale",
        "",
        "the force loop's gain factor: 1 until a limit lowers it (the chatter observer backing off);"
        " the loop applies it from the next sample",
    ),
)
#: The supervisor's own state.
STATE = layout(
    "supervisor state",
    Field("peak", "N", "the largest contact force seen"),
    Field("reported", "", "a violation was reported", "bool"),
    Field("limit", "", "the limit that tripped (its index; −1: none)", "i8"),
    Field("detail", "", "its detail", "i8"),
)
#: The phases by the code a limit sees (any other: 1).
PHASE_CODES = {"approach": 0, "polish": 2, "retract": 3}


@kernel
def supervise(
    x: np.ndarray, st: np.ndarray, lp: np.ndarray, ls: np.ndarray, x_at: np.ndarray, s_at: np.ndarray,
    checks: Any,
) -> bool:  # fmt: skip
    """Run the limits ``checks`` (parameters ``lp`` and state ``ls``, a row each) on the inputs
    ``x``; return whether one tripped now. The supervisor's state ``st`` then names it, and
    ``x_at`` and ``s_at`` hold the inputs and that limit's state at the trip."""
    fn = x[INPUTS.fn]
    st[STATE.peak] = max(st[STATE.peak], fn)
    checking = st[STATE.reported] == 0.0 and x[INPUTS.phase] != 3.0
    x[INPUTS.checking] = 1.0 if checking else 0.0
    for i in range(len(checks)):
        detail = checks[i](lp[i], ls[i], x)
        if detail != 0 and checking:
            st[STATE.reported], st[STATE.limit], st[STATE.detail] = 1.0, i, detail
            for k in range(x.shape[0]):
                x_at[k] = x[k]
            for k in range(ls.shape[1]):
                s_at[k] = ls[i, k]
            return True
    return False


@dataclass(frozen=True)
class AbortReason:
    """Why the job stopped: the limit (``what``), a sentence, the time [s] and the tool centre
    (x, y) [m] and path arc length s [m] when it happened."""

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


@dataclass(frozen=True)
class SupervisorLimits:
    """The built-in limits' settings (SI; a limit of inf is off): the force, with its predictive
    trip above ``guard`` × the limit when the rise over the last ``horizon`` [s] would carry it
    past within another horizon; the penetration; the tool angle; the contact lost once the
    polishing has touched; the joints within their ranges less a margin; the tool centre within
    the workspace; the approach's time. ``extra`` holds each plugin limit's keys by name (its
    ``config`` model, :func:`polishbot.plugins.limits`); a plugin limit not named is off."""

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
    #: A force reading above this is contact [N] (0: any positive reading, the true force's).
    contact_threshold: float = 0.0
    #: The chatter observer (:mod:`polishbot.sim.loop.chatter`): the force's oscillation RMS
    #: above the band's edge that backs the force gain off, then stops the job [N] (inf: off);
    #: the band's lower edge [Hz]; the gain's factor when backing off.
    chatter_rms: float = math.inf
    chatter_band_hz: float = 30.0
    chatter_backoff: float = 0.5
    extra: tuple[tuple[str, Any], ...] = ()


@dataclass
class Tables:
    """The limits as the loop takes them: their checks, parameters and state (a row each)."""

    names: tuple[str, ...]
    checks: tuple[Any, ...]
    lp: np.ndarray
    ls: np.ndarray


def tables(limits: SupervisorLimits) -> Tables:
    """Return the registered limits' parameters (from ``limits``) and zeroed state, a row each."""
    reg = list(plugins.limits().values())
    keys = dict(limits.extra)
    params = []
    for item in reg:
        if item.config is not None and item.name not in keys:  # a plugin limit not configured: off
            params.append(np.zeros(spec(item.params).size))
            continue
        params.append(np.asarray(item.build(limits, keys.get(item.name)), dtype=np.float64))
    width_p = max(p.size for p in params)
    width_s = max(spec(item.state).size for item in reg)
    lp = np.zeros((len(reg), width_p))
    for i, p in enumerate(params):
        lp[i, : p.size] = p
    ls = np.zeros((len(reg), width_s))
    return Tables(tuple(item.name for item in reg), tuple(item.check for item in reg), lp, ls)


def reason(tab: Tables, st: np.ndarray, x_at: np.ndarray, s_at: np.ndarray) -> AbortReason | None:
    """Return the reason of the limit the supervisor's state ``st`` names (None: none)."""
    if st[STATE.reported] == 0.0:
        return None
    i = int(st[STATE.limit])
    item = plugins.limits()[tab.names[i]]
    x = unpack(INPUTS, x_at)
    p = unpack(item.params, tab.lp[i, : spec(item.params).size])
    s = unpack(item.state, s_at[: spec(item.state).size])
    message = item.message(p, s, x, int(st[STATE.detail]))
    return AbortReason(item.name, message, x["t"], x["cx"], x["cy"], x["s"])


class Supervisor:
    """The monitor run from Python, sample by sample (``compiled``: the kernel compiled, else in
    the interpreter): the registered limits with the settings ``limits``."""

    def __init__(self, limits: SupervisorLimits, compiled: bool = False) -> None:
        self.limits = limits
        self.compiled = compiled
        self.tables = tables(limits)
        self.state = new(STATE, limit=-1.0)
        self.x = new(INPUTS, dt=limits.dt, gain_scale=1.0)
        self.x_at = new(INPUTS)
        self.s_at = np.zeros(self.tables.ls.shape[1])
        self.reason: AbortReason | None = None

    @property
    def force_peak(self) -> float:
        """Return the largest contact force seen [N]."""
        return float(self.state[STATE.peak])

    def step(
        self, t: float, phase: str, q: Sequence[float], fn: float, penetration: float,
        tool_angle_error: float, cx: float, cy: float, s: float, touched: bool, phase_time: float,
        qd: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> AbortReason | None:  # fmt: skip
        """Return the violation at this sample (once; None otherwise). ``phase`` is the loop's
        phase ("approach", "polish", "retract"), ``touched`` whether the polishing has had
        contact, ``phase_time`` how long the current phase has run [s]."""
        x = self.x
        x[INPUTS.t], x[INPUTS.phase] = t, PHASE_CODES.get(phase, 1)
        x[INPUTS.q : INPUTS.q + 3] = q
        x[INPUTS.qd : INPUTS.qd + 3] = qd
        x[INPUTS.fn], x[INPUTS.penetration], x[INPUTS.angle_error] = fn, penetration, tool_angle_error
        x[INPUTS.contact] = 1.0 if fn > self.limits.contact_threshold else 0.0
        x[INPUTS.cx], x[INPUTS.cy], x[INPUTS.s] = cx, cy, s
        x[INPUTS.touched], x[INPUTS.phase_time] = float(touched), phase_time
        tab = self.tables
        checks = tuple(Fn(plugins.LIMIT_CHECK, c) for c in tab.checks)
        tripped = call(
            supervise, x, self.state, tab.lp, tab.ls, self.x_at, self.s_at, checks, compiled=self.compiled
        )
        if not tripped:
            return None
        self.reason = reason(tab, self.state, self.x_at, self.s_at)
        return self.reason
