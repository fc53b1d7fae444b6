"""The deputy body indexing the shell between meridian passes with its own jerk-limited motion
(its rotor and controller: :mod:`polishbot.sim.loop.blocks.deputy`).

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

from polishbot.planning import plan_scurve
from polishbot.sim.loop.blocks.deputy import DeputyParams, deputy_step, rotor_gains

__all__ = ["DeputyBody", "IndexMove"]

Array = npt.NDArray[np.float64]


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
            tau_s, saturated, angle, rate = deputy_step(
                j, b, lim, kp, kd, self.angle, self.rate, float(ref), float(ref_v), float(ref_a), 0.0, dt
            )  # fmt: skip
            rows.append((t0 + k * dt, self.angle, ref, tau_s, float(saturated)))
            self.angle, self.rate = angle, rate
            k += 1
            if k > n_move:
                settled_for = settled_for + 1 if abs(self.angle - target) < p.settle_tolerance_rad else 0
                if settled_for >= 10 or k >= max_k:
                    break
        rows.append((t0 + k * dt, self.angle, target, 0.0, 0.0))
        a_rows = np.array(rows)
        return IndexMove(a_rows[:, 0], a_rows[:, 1], a_rows[:, 2], a_rows[:, 3], a_rows[:, 4] > 0.5)
