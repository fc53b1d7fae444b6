"""The deputy body: the rotary axis that turns the shell about x, indexing it between meridian
passes with its own jerk-limited motion.

Model (SI): a rigid rotor of inertia J [kg·m²] with viscous friction b [N·m·s/rad], driven by a
motor torque τ limited to ±τ_max:

    J φ̈ = τ − b φ̇.

Each index turns the shell by Δφ along a 7-phase S-curve (the planner of the planning issue,
applied to the angle: ω_max, α_max, j_max), tracked by computed torque with PD feedback,
τ = J (φ̈_ref + K_p e + K_d ė) + b φ̇_ref (natural frequency ``bandwidth`` [Hz], damping 0.9),
then held until the error has settled below ``settle_tolerance`` (or for ``max_settle`` s).
The rotor is integrated exactly between control samples (the torque held: a first-order
system in φ̇), at the control period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numba.extending import register_jitable
from pydantic import Field

from polishbot._model import FrozenModel
from polishbot.planning import plan_scurve

__all__ = ["DeputyBody", "DeputyParams", "IndexMove", "rotor_step"]

Array = npt.NDArray[np.float64]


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


def rotor_step(
    params: DeputyParams, angle: float, rate: float, torque: float, dt: float
) -> tuple[float, float]:
    """Return (φ [rad], φ̇ [rad/s]) after ``dt`` [s] of J φ̈ = τ − b φ̇ with the total torque τ
    [N·m] held: the exact solution of the first-order system in φ̇."""
    return rotor_advance(params.inertia_kg_m2, params.friction_N_m_s, angle, rate, torque, dt)


@register_jitable
def rotor_advance(
    j: float, b: float, angle: float, rate: float, torque: float, dt: float
) -> tuple[float, float]:
    """:func:`rotor_step` on plain floats (inertia j [kg·m²], friction b [N·m·s]): the
    interpreter runs it for the deputy block, numba compiles it into the loop's kernel."""
    if b > 0:
        decay = math.exp(-b * dt / j)
        w_inf = torque / b
        return angle + w_inf * dt + (rate - w_inf) * (1.0 - decay) * j / b, w_inf + (rate - w_inf) * decay
    return angle + rate * dt + 0.5 * torque / j * dt * dt, rate + torque / j * dt


def rotor_gains(params: DeputyParams) -> tuple[float, float]:
    """Return the computed-torque loop's K_p [1/s²] and K_d [1/s]: natural frequency
    ``bandwidth_Hz``, damping 0.9."""
    wn = 2.0 * math.pi * params.bandwidth_Hz
    return wn * wn, 2.0 * 0.9 * wn


@dataclass(frozen=True)
class IndexMove:
    """One index of the shell: time [s], angle φ and its reference [rad], torque [N·m]."""

    t: Array
    angle: Array
    reference: Array
    torque: Array
    saturated: npt.NDArray[np.bool_]

    @property
    def duration(self) -> float:
        """Return the move's time, the settling included [s]."""
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    @property
    def max_error(self) -> float:
        """Return the largest |φ − φ_ref| during the move [rad]."""
        return float(np.max(np.abs(self.angle - self.reference))) if len(self.t) else 0.0

    @property
    def final_error(self) -> float:
        """Return |φ − φ_target| at the end of the move [rad]."""
        return float(abs(self.angle[-1] - self.reference[-1])) if len(self.t) else 0.0


class DeputyBody:
    """The rotor's state (φ, φ̇) and :meth:`index` moves; starts at rest at ``angle`` [rad]."""

    def __init__(self, params: DeputyParams, dt: float = 1e-3, angle: float = 0.0) -> None:
        self.p = params
        self.dt = dt
        self.angle = float(angle)
        self.rate = 0.0

    def index(self, delta: float, t0: float = 0.0) -> IndexMove:
        """Turn the shell by ``delta`` [rad] from rest; return the move, starting at t0 [s]."""
        p, dt = self.p, self.dt
        start = self.angle
        sign = 1.0 if delta >= 0 else -1.0
        prof = plan_scurve(abs(delta), 0.0, 0.0, p.speed_max_rad_s, p.accel_max_rad_s2, p.jerk_max_rad_s3)
        n_move = max(1, math.ceil(prof.duration / dt))
        t_prof = np.minimum(np.arange(n_move + 1) * dt, prof.duration)
        s, v, a = prof.sample(t_prof)[:3]
        kp, kd = rotor_gains(p)
        j, b, lim = p.inertia_kg_m2, p.friction_N_m_s, p.torque_max_N_m
        rows: list[tuple[float, float, float, float, float]] = []
        target = start + sign * abs(delta)
        k, settled_for = 0, 0
        max_k = n_move + math.ceil(p.max_settle_s / dt)
        while True:
            i = min(k, n_move)
            ref, ref_v, ref_a = start + sign * s[i], sign * v[i], sign * a[i]
            e, ed = ref - self.angle, ref_v - self.rate
            tau = j * (ref_a + kp * e + kd * ed) + b * ref_v
            tau_s = min(max(tau, -lim), lim)
            rows.append((t0 + k * dt, self.angle, ref, tau_s, float(tau_s != tau)))
            self.angle, self.rate = rotor_step(p, self.angle, self.rate, tau_s, dt)
            k += 1
            if k > n_move:
                settled_for = settled_for + 1 if abs(self.angle - target) < p.settle_tolerance_rad else 0
                if settled_for >= 10 or k >= max_k:
                    break
        rows.append((t0 + k * dt, self.angle, target, 0.0, 0.0))
        a_rows = np.array(rows)
        return IndexMove(a_rows[:, 0], a_rows[:, 1], a_rows[:, 2], a_rows[:, 3], a_rows[:, 4] > 0.5)
