"""The loop's log, declared once: each row's fields (:data:`LOG`, one row per control sample),
the estimator's answers at the queries (:data:`QUERY`), and :class:`LoopLog`, the time series of
a run by name.

The kernel writes the rows by these names; :class:`LoopLog`'s series are the same fields, taken
by name (:func:`polishbot.layout.table`); the run folder's CSV and Parquet columns are the
fields' ``columns`` (:func:`export_columns`), converted from SI to the edge's units in one place
(:func:`polishbot.units.convert`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from polishbot import units
from polishbot.layout import Field, layout, spec
from polishbot.sim.loop.blocks.supervisor import AbortReason
from polishbot.sim.loop.phases import POLISH

__all__ = ["DEPUTY_LOG", "LOG", "QUERY", "WRENCH", "LoopLog", "export_columns"]

Array = npt.NDArray[np.float64]

#: The deputy body's part of a log row (:data:`LOG`'s ``deputy``).
DEPUTY_LOG = layout(
    "deputy body log",
    Field("phi", "rad", "the shell's angle φ"),
    Field("phi_ref", "rad", "its reference φ_ref"),
    Field("rate", "rad/s", "its rate φ̇"),
    Field("torque", "N·m", "the motor's torque"),
    Field("load", "N·m", "the tool's friction's load on the shell"),
    Field("saturated", "", "the motor saturated", "bool"),
    Field("shift", "m", "the runout's shift of the wall along y"),
)
#: The wall's force on the tool (:data:`LOG`'s ``contact_wrench``): in the arm's plane with the
#: friction, and its moment about the tool's centre.
WRENCH = layout(
    "contact wrench",
    Field("fx", "N", "the force, x"),
    Field("fy", "N", "the force, y"),
    Field("moment", "N·m", "the moment about the tool's centre"),
)
#: One row of the log: the state at t_k and what the loop commanded at sample k (held to t_k+1).
LOG = layout(
    "loop log row",
    Field("t", "s", "the sample's time t_k", columns=(("t_s", "s"),)),
    Field(
        "q",
        "m, rad, rad",
        "the joints (d1, θ2, θ3)",
        length=3,
        columns=(("d1_m", "m"), ("theta2_rad", "rad"), ("theta3_rad", "rad")),
    ),
    Field(
        "q_ref",
        "m, rad, rad",
        "their references",
        length=3,
        columns=(("d1_ref_m", "m"), ("theta2_ref_rad", "rad"), ("theta3_ref_rad", "rad")),
    ),
    Field(
        "u",
        "N, N·m, N·m",
        "the motor forces of the relative joints (F1, u2, u3), saturated",
        length=3,
        columns=(("F1_N", "N"), ("u2_Nm", "N·m"), ("u3_Nm", "N·m")),
    ),
    Field("normal_force", "N", "the contact's normal force F_n", columns=(("normal_force_N", "N"),)),
    Field("bite", "m", "the commanded bite δ_c", columns=(("bite_mm", "mm"),)),
    Field(
        "wall_mode",
        "m",
        "the wall's deflection w under the tool (its oscillators' sum)",
        columns=(("wall_mode_mm", "mm"),),
    ),
    Field(
        "tool_centre",
        "m",
        "the tool centre (x, y)",
        length=2,
        columns=(("tool_x_mm", "mm"), ("tool_y_mm", "mm")),
    ),
    Field("gamma_cmd", "rad", "the tool angle commanded", columns=(("tool_angle_deg", "deg"),)),
    Field(
        "correction",
        "m",
        "the sensed offset of the wall from the drawing along its normal",
        columns=(("distance_correction_mm", "mm"),),
    ),
    Field("saturated", "", "the motors saturated", "bool", columns=(("saturated", ""),)),
    Field("sensed", "", "a sensed correction in use", "bool", columns=(("sensed", ""),)),
    Field("phase", "", "the phase's code (polishbot.sim.loop.phases.PHASES)", "i1"),
    Field("plan_index", "", "the plan's sample in use", "i8"),
    Field(
        "qd",
        "m/s, rad/s, rad/s",
        "the joint rates",
        length=3,
        columns=(("d1_rate_m_s", "m/s"), ("theta2_rate_rad_s", "rad/s"), ("theta3_rate_rad_s", "rad/s")),
    ),
    Field("wall_rate", "m/s", "the wall's rate ẇ", columns=(("wall_mode_rate_mm_s", "mm/s"),)),
    Field(
        "wall_compliance",
        "m/N",
        "the wall's static normal compliance at the nearest wall point (its oscillators' sum)",
        columns=(("wall_compliance_m_N", "m/N"),),
    ),
    Field(
        "gain_scale",
        "",
        "the force loop's gain factor (below 1: the chatter observer backed it off)",
        columns=(("force_gain_scale", ""),),
    ),
    Field(
        "wall_mode_hz",
        "Hz",
        "the frequency of the wall's mode there (the shell's dominant mode at the tool)",
        columns=(("wall_mode_hz", "Hz"),),
    ),
    Field(
        "contact_wrench",
        ", ".join(f.unit for f in spec(WRENCH)),
        "the wall's force on the tool (WRENCH)",
        length=spec(WRENCH).size,
    ),
    Field(
        "slip",
        "m/s",
        "the contact point's sliding: in the plane, out of it",
        length=2,
        columns=(("slip_mm_s", "mm/s"), ("slip_out_of_plane_mm_s", "mm/s")),
    ),
    Field(
        "deputy",
        ", ".join(f.unit for f in spec(DEPUTY_LOG)),
        "the deputy body (DEPUTY_LOG)",
        length=spec(DEPUTY_LOG).size,
    ),
    Field("force_ref", "N", "the force loop's set point F_ref", columns=(("force_set_point_N", "N"),)),
    Field(
        "measured_force",
        "N",
        "the force the controller saw: the force sensor's reading, filtered, the tool's weight"
        " compensated (F_n itself without a sensor)",
        columns=(("measured_force_N", "N"),),
    ),
    Field("mount_angle", "rad", "the sensor mount's angle φ"),
    Field("mode", "", "the force controller's mode's code, or after its modes the phase's", "i8"),
)
#: The estimator's answer at a query (one row per query).
QUERY = layout(
    "loop query row",
    Field("k", "", "the sample it is for", "i8"),
    Field("valid", "", "valid, and not stale", "bool"),
    Field("stale", "", "stale", "bool"),
    Field("point", "m", "the wall point (0 unless valid)", length=2),
    Field("gamma", "rad", "γ there (0 unless valid)"),
    Field("taken", "", "the tracks took it", "bool"),
)


@dataclass(frozen=True)
class LoopLog:
    """Time series of one run (SI), one row per control sample k: :data:`LOG`'s fields by name,
    then what the loop derives from them.

    path_error (where the tool touches the real wall — its point nearest to the tool's centre —
    to the planned point of the same sample carried onto the real wall); touch (the real wall's
    point nearest the tool centre) and the arc lengths touch_s and wanted_s of the path error's
    two ends on the real wall; the estimator's answers at its queries (est_valid: valid by the
    estimator; est_taken: taken by the tracks); force_mode, the mode's name per row; every
    rangefinder reading as delivered (rows of :data:`polishbot.sensing.array.READING`); and the
    outcome: status ("completed" or "aborted"), abort_reason, force_peak [N].
    """

    t: Array
    q: Array
    q_ref: Array
    u: Array
    normal_force: Array
    bite: Array
    path_error: Array
    wall_mode: Array
    saturated: npt.NDArray[np.bool_]
    sensed: npt.NDArray[np.bool_]
    force_mode: tuple[str, ...] = ()
    gamma_cmd: Array | None = None
    correction: Array | None = None
    est_index: npt.NDArray[np.int64] | None = None
    est_valid: npt.NDArray[np.bool_] | None = None
    est_stale: npt.NDArray[np.bool_] | None = None
    est_point: Array | None = None
    est_gamma: Array | None = None
    sensor_faults: dict[str, int] | None = None
    touch: Array | None = None
    phase: npt.NDArray[np.int8] | None = None
    plan_index: npt.NDArray[np.int64] | None = None
    tool_centre: Array | None = None
    status: str = "completed"
    abort_reason: AbortReason | None = None
    force_peak: float = 0.0
    est_taken: npt.NDArray[np.bool_] | None = None
    qd: Array | None = None
    wall_rate: Array | None = None
    wall_compliance: Array | None = None
    wall_mode_hz: Array | None = None
    gain_scale: Array | None = None
    readings: Array | None = None
    mount_angle: Array | None = None
    contact_wrench: Array | None = None
    slip: Array | None = None
    deputy: Array | None = None
    force_ref: Array | None = None
    touch_s: Array | None = None
    wanted_s: Array | None = None
    measured_force: Array | None = None

    @property
    def polishing(self) -> npt.NDArray[np.bool_]:
        """Return which rows belong to the polishing (the planned feed)."""
        if self.phase is None:
            return np.ones(len(self.t), dtype=bool)
        return np.asarray(self.phase == POLISH)


def export_columns(log: LoopLog) -> dict[str, Any]:
    """Return the log's series that :data:`LOG` gives columns of, by column name, each in its
    edge's unit (the fields a run did not log left out)."""
    out: dict[str, Any] = {}
    for f in spec(LOG):
        if not f.columns:
            continue
        value = getattr(log, f.name, None)
        if value is None:
            continue
        arr = np.asarray(value)
        for i, ((name, edge), si) in enumerate(zip(f.columns, f.units, strict=True)):
            col = arr if f.length == 1 else arr[:, i]
            if col.dtype == np.bool_:
                out[name] = col.astype(np.int64)
            else:
                out[name] = units.convert(col.astype(np.float64), si, edge) if edge else col
    return out
