"""The deputy body: the rotary axis that turns the shell about x, in the loop (the spiral) and
indexing it between meridian passes (:mod:`polishbot.sim.coverage.indexing`).

Model (SI): a rigid rotor of inertia J [kg·m²] with viscous friction b [N·m·s/rad], driven by a
motor torque τ limited to ±τ_max: J φ̈ = τ − b φ̇ − τ_load. It follows its reference (φ_ref, φ̇_ref,
φ̈_ref) by computed torque with PD feedback, τ = J (φ̈_ref + K_p e + K_d ė) + b φ̇_ref (natural
frequency ``bandwidth`` [Hz], damping 0.9), saturated at ±τ_max; the rotor then advances one
period, exactly (the torque held: a first-order system in φ̇), under the motor's torque and the
load the tool's friction puts on the shell (the plant's shell torque at the sample, held). The
controller does not know the load: it is what the PD's error rejects. In the spiral the rate φ̇ is
the plant's input for the next period, and so is the shell's runout on the turning body, an
eccentricity e at phase φ_e that moves the wall in the arm's plane by Δy = e·cos(φ + φ_e).
"""

from __future__ import annotations

import math

from pydantic import Field

from polishbot._model import FrozenModel
from polishbot.kernels import kernel
from polishbot.layout import Field as Slot
from polishbot.layout import layout

__all__ = [
    "PARAMS", "STATE", "DeputyBlock", "DeputyParams", "deputy_step", "rotor_advance", "rotor_gains",
    "wall_shift",
]  # fmt: skip

#: The rotor and its controller as the loop takes them.
PARAMS = layout(
    "deputy body parameters",
    Slot("inertia", "kg·m²", "J"),
    Slot("friction", "N·m·s", "b"),
    Slot("torque_max", "N·m", "τ_max"),
    Slot("kp", "1/s²", "the PD's K_p"),
    Slot("kd", "1/s", "the PD's K_d"),
)
#: The rotor's state in the loop.
STATE = layout(
    "deputy body state",
    Slot("angle", "rad", "φ"),
    Slot("rate", "rad/s", "φ̇"),
    Slot("torque", "N·m", "the motor's last torque"),
    Slot("saturated", "", "it saturated", "bool"),
)


class DeputyParams(FrozenModel):
    """The deputy body's rotor, limits and index controller (SI, radians)."""

    inertia_kg_m2: float = Field(5.0, gt=0, le=1e4, allow_inf_nan=False)
    friction_N_m_s: float = Field(0.5, ge=0, le=1e4, allow_inf_nan=False)
    torque_max_N_m: float = Field(40.0, gt=0, le=1e5, allow_inf_nan=False)
    speed_max_rad_s: float = Field(1.0, gt=0, le=100.0, allow_inf_nan=False)
    accel_max_rad_s2: float = Field(2.0, gt=0, le=1e3, allow_inf_nan=False)
    jerk_max_rad_s3: float = Field(20.0, gt=0, le=1e5, allow_inf_nan=False)
    bandwidth_Hz: float = Field(8.0, gt=0, le=100.0, allow_inf_nan=False)
    settle_tolerance_rad: float = Field(1e-4, gt=0, le=0.1, allow_inf_nan=False)
    max_settle_s: float = Field(1.0, ge=0, le=60.0, allow_inf_nan=False)


def rotor_gains(params: DeputyParams) -> tuple[float, float]:
    """Return the computed-torque loop's K_p [1/s²] and K_d [1/s]: natural frequency
    ``bandwidth_Hz``, damping 0.9."""
    wn = 2.0 * math.pi * params.bandwidth_Hz
    return wn * wn, 2.0 * 0.9 * wn


@kernel
def rotor_advance(
    j: float, b: float, angle: float, rate: float, torque: float, dt: float
) -> tuple[float, float]:
    """Return (φ [rad], φ̇ [rad/s]) after ``dt`` [s] of J φ̈ = τ − b φ̇ with the total torque τ
    [N·m] held (inertia j [kg·m²], friction b [N·m·s]): the exact solution."""
    if b > 0:
        decay = math.exp(-b * dt / j)
        w_inf = torque / b
        return angle + w_inf * dt + (rate - w_inf) * (1.0 - decay) * j / b, w_inf + (rate - w_inf) * decay
    return angle + rate * dt + 0.5 * torque / j * dt * dt, rate + torque / j * dt


@kernel
def deputy_step(
    j: float, b: float, tmax: float, kp: float, kd: float, angle: float, rate: float, ref: float,
    ref_v: float, ref_a: float, load: float, dt: float,
) -> tuple[float, bool, float, float]:  # fmt: skip
    """Return the motor's torque [N·m] (saturated), whether it saturated, and the rotor's φ
    [rad] and φ̇ [rad/s] after one period following the reference under the load torque
    ``load`` [N·m]."""
    e, ed = ref - angle, ref_v - rate
    tau = j * (ref_a + kp * e + kd * ed) + b * ref_v
    tau_s = min(max(tau, -tmax), tmax)
    phi, phid = rotor_advance(j, b, angle, rate, tau_s + load, dt)
    return tau_s, tau_s != tau, phi, phid


@kernel
def wall_shift(runout: float, phase: float, angle: float, rate: float) -> tuple[float, float]:
    """Return the runout's shift of the wall along y [m] and its rate [m/s] at the rotor's φ, φ̇."""
    a = angle + phase
    return runout * math.cos(a), -runout * math.sin(a) * rate


class DeputyBlock:
    """The deputy body in the loop: its parameters, the reference per plan sample (``angle``,
    ``rate``, ``accel``, sequences, SI), the runout, and the rotor's start (φ, φ̇); after the
    pass, where it ended (``angle``, ``rate``, the last ``torque`` and ``saturated``)."""

    def __init__(
        self,
        params: DeputyParams,
        angle: list[float],
        rate: list[float],
        accel: list[float],
        dt: float,
        runout: float = 0.0,
        runout_phase: float = 0.0,
    ) -> None:
        self.p = params
        self.runout = float(runout)
        self.runout_phase = float(runout_phase)
        self.ref = (angle, rate, accel)
        self.dt = dt
        self.kp, self.kd = rotor_gains(params)
        self.angle = float(angle[0])
        self.rate = float(rate[0])
        self.torque = 0.0
        self.saturated = False
