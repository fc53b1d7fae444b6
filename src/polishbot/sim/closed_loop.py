"""The closed loop of one pass: planned feed along a wall, the sensed wall correcting it,
inverse kinematics to joint references, computed-torque joint control, and an outer loop that
regulates the contact force along the wall's normal.

At each 1 kHz control sample k:

1. the planned trajectory gives the contact point p(k) on the drawing's wall, its tangent γ(k);
   with sensing, the rangefinders take their readings (at their own rates) and, every few
   samples, the estimated wall's difference from the drawing (low-passed) turns the tool to
   the estimated γ and moves p(k) along the normal;
2. the outer force loop turns the force error e_F = F_d − F_n into the commanded bite δ_c (how
   far the tool's target lies beyond the wall along −n̂), δ_c = F_d / k + c_F·u_F, with u_F from
   PID, HSIC or ExtendedHSIC (their output scaled by ``force_gain`` [m per unit]);
3. inverse kinematics of the tool centre p(k) + (r − δ_c) n̂ with the tool's axis along the
   (estimated) normal gives q_ref; the rates and accelerations fed forward are those of the
   planned motion (at the nominal bite F_d / k);
4. the joint loops: computed torque u = motor_forces(ID(q, q̇, q̈_ref + K_p e + K_d ė)) by
   default, or independent joint PID with (optionally) the inverse dynamics of the reference fed
   forward; saturated at the actuator limits;
5. the plant advances 1 ms (RK4, two substeps).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from polishbot.control.base import Controller
from polishbot.environment import Surface
from polishbot.errors import ParameterError
from polishbot.planning import PathTrajectory
from polishbot.robot import RobotParams, inverse_kinematics, inverse_kinematics_s, mass_matrix
from polishbot.robot import _dynamics_generated as gen
from polishbot.sensing import ArrayPose, RangefinderArray, WallEstimator
from polishbot.sim.plant import ArmPlant

__all__ = ["JOINT_CONTROL", "LoopLog", "SensingLoop", "run_closed_loop"]

#: The inner joint loops: computed torque (ID of the measured state with the PD-corrected
#: reference acceleration), independent joint PID, or joint PID plus the inverse dynamics of
#: the reference as feed-forward.
JOINT_CONTROL = ("computed-torque", "pid", "pid+feedforward")

Array = npt.NDArray[np.float64]


@dataclass
class SensingLoop:
    """The rangefinder array and the estimator in the loop, and how the loop uses them.

    The mount's servo aims the bisector of sensors 2 and 3 at the planned point ``look_ahead``
    [s] ahead. Every ``estimate_every`` control samples the estimator is asked where the drawing's normal
    through the planned point meets the wall. A valid estimate corrects the drawing: its angle's
    difference from the drawing's γ turns the tool, and (with ``correct_distance``) its wall
    point's offset along the normal moves the planned point, each through a first-order
    low-pass (time constants ``angle_time_constant`` and ``distance_time_constant`` [s]; the
    corrections are held between answers),
    the distance clamped to ±``max_correction`` [m], so that the force loop only trims what the
    sensors could not see (the ranges' noise, ~1 mm, passed straight through the contact
    stiffness would be tens of N). An answer further than ``max_angle`` [rad] or twice
    ``max_correction`` from the drawing is rejected as implausible (counted in the faults as
    ``estimate_rejected``) and the last correction kept. Each accepted answer moves the
    corrections as far as its own uncertainty allows: the low-pass gains are scaled by the
    estimate's confidence 1/(1 + (σ_γ/γ_ref)²) for the angle and by 1/(1 + (σ_d/σ_ref)²),
    σ_ref = ``distance_sigma_ref`` [m], for the distance (near the knuckles, where the local fit
    is poorest, σ_d grows to a millimetre and the correction barely moves).
    """

    array: RangefinderArray
    estimator: WallEstimator
    estimate_every: int = 10
    correct_distance: bool = False
    angle_time_constant: float = 0.1
    distance_time_constant: float = 1.0
    max_correction: float = 0.01
    max_angle: float = math.radians(10.0)
    look_ahead: float = 0.0
    distance_sigma_ref: float = 3e-4


@dataclass(frozen=True)
class LoopLog:
    """Time series of one run (SI): t, q, q_ref, motor forces u, contact force F_n, force
    command δ_c, path error (where the tool touches the real wall — its point nearest to the
    tool's centre — to the planned point carried onto the real wall, its nearest point there),
    the wall mode w, whether the actuators saturated and whether the target came from the
    sensed wall."""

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
    #: The tool angle commanded [rad] and the sensed correction of the wall's distance [m]
    #: (positive: the wall lies beyond the drawing); the drawing's γ and 0 without sensing.
    gamma_cmd: Array | None = None
    correction: Array | None = None
    #: At the samples where the estimator was asked: sample index, whether the estimate was
    #: valid, stale, its wall point [m] and γ [rad] (the last valid ones held when not valid).
    est_index: npt.NDArray[np.int64] | None = None
    est_valid: npt.NDArray[np.bool_] | None = None
    est_stale: npt.NDArray[np.bool_] | None = None
    est_point: Array | None = None
    est_gamma: Array | None = None
    sensor_faults: dict[str, int] | None = None
    #: Where the tool touches the real wall (its point nearest to the tool's centre) [m], (n, 2).
    touch: Array | None = None


def run_closed_loop(
    robot: RobotParams,
    wall: Surface,
    trajectory: PathTrajectory,
    force_controller: Controller,
    desired_force: float = 20.0,
    force_gain: float = 1e-4,
    joint_bandwidth_hz: float = 15.0,
    substeps: int = 2,
    joint_control: str = "computed-torque",
    plant: ArmPlant | None = None,
    sensing: SensingLoop | tuple[RangefinderArray, WallEstimator] | None = None,
    progress: Callable[[int], None] | None = None,
) -> LoopLog:
    """Run the loop along ``trajectory`` (sampled at the controller's period) on ``wall``.

    ``wall`` is the real wall; the trajectory's points and tangents come from the drawing.
    With ``sensing`` (a :class:`SensingLoop`, or an array and an estimator, asked every sample,
    the angle corrected only), the estimated wall corrects the drawing as :class:`SensingLoop`
    describes. ``joint_control`` is one of :data:`JOINT_CONTROL`; ``substeps`` the RK4 steps
    per control period. ``progress`` is called every 1000 samples with the number done.
    Raises :class:`~polishbot.robot.UnreachableError` if the planned path leaves the arm's
    workspace, :class:`~polishbot.sim.plant.IntegrationError` if the integration goes unstable.
    """
    if isinstance(sensing, tuple):
        sensing = SensingLoop(sensing[0], sensing[1], estimate_every=1)
    dt = float(trajectory.t[1] - trajectory.t[0])
    plant = plant or ArmPlant(robot, wall)
    if joint_control not in JOINT_CONTROL:
        raise ParameterError("joint_control", joint_control, f"must be one of {', '.join(JOINT_CONTROL)}")
    wn = 2.0 * math.pi * joint_bandwidth_hz
    kp, kd = wn * wn, 2.0 * 0.9 * wn
    lim1, lim2, lim3 = robot.f1_max, robot.tau2_max, robot.tau3_max
    pts, tans = trajectory.point, trajectory.tangent
    gam = np.arctan2(tans[:, 1], tans[:, 0])
    normals = np.column_stack([np.sin(gam), -np.cos(gam)])
    n = len(trajectory.t)
    force_controller.reset()
    bite0 = desired_force / plant.contact.stiffness
    # The first reference, and the plant starting there at rest.
    start = pts[0] - bite0 * normals[0]
    q0 = inverse_kinematics(robot, start[0], start[1], gam[0])
    y = [float(q0[0]), float(q0[1]), float(q0[2]), 0.0, 0.0, 0.0, 0.0, 0.0]
    # The rates and accelerations fed forward come from the planned motion alone (the nominal
    # bite); the force loop's bite moves the position reference only, so that its sample-to-
    # sample changes are not differentiated twice into huge accelerations.
    nominal = pts - bite0 * normals
    q_nom = inverse_kinematics(robot, nominal[:, 0], nominal[:, 1], gam)
    qd_nom = np.gradient(q_nom, dt, axis=0)
    qdd_nom = np.gradient(qd_nom, dt, axis=0)
    # The loop runs on plain floats (numpy per sample would cost more than the plant).
    pts_l, nrm_l, gam_l = pts.tolist(), normals.tolist(), gam.tolist()
    qd_l: list[list[float]] = qd_nom.tolist()  # type: ignore[assignment]
    qdd_l: list[list[float]] = qdd_nom.tolist()  # type: ignore[assignment]
    t_l: list[float] = trajectory.t.tolist()
    consts, r = robot.dynamics_constants, robot.r
    inv_dyn = gen.inverse_dynamics_s
    sensed = _SensedCorrection(sensing, robot, pts, dt) if sensing is not None else None
    rows: list[tuple[float, ...]] = []
    modes: list[str] = []
    ref2, ref3 = y[1], y[2]
    # Independent joint PID (joint_control "pid", "pid+feedforward"): gains per joint from the
    # diagonal of M at the start, the bandwidth wn, damping 0.9 and an integral corner at wn/5.
    m_diag = np.diag(mass_matrix(robot, q0)).tolist()
    kp_j = [m * wn * wn for m in m_diag]
    kd_j = [m * 2.0 * 0.9 * wn for m in m_diag]
    ki_j = [k * wn / 5.0 for k in kp_j]
    integ = [0.0, 0.0, 0.0]
    feedforward = joint_control == "pid+feedforward"
    computed_torque = joint_control == "computed-torque"
    saturated = False
    fn = plant.observe(np.array(y))[0]
    update = force_controller.update
    for k in range(n):
        u_f = update(desired_force - fn)
        modes.append(force_controller.mode)
        bite = bite0 + force_gain * u_f
        px, py = pts_l[k]
        nx, ny = nrm_l[k]
        gamma = gam_l[k]
        corr_g = correction = 0.0
        if sensed is not None:
            corr_g, correction = sensed.step(k, t_l[k], y[0] + robot.l1, px, py, nx, ny, gamma)
            px, py = px - correction * nx, py - correction * ny
        # The tool's centre goes along the drawing's normal (bitten in by δ_c); its axis along
        # the (estimated) wall normal: a spherical tool touches the wall at the same place at
        # any angle, so an error of the estimated γ turns the tool without moving its track.
        g_tool = gamma + corr_g
        ntx, nty = math.sin(g_tool), -math.cos(g_tool)
        cx_ref, cy_ref = px + (r - bite) * nx, py + (r - bite) * ny
        r1, r2, r3 = inverse_kinematics_s(robot, cx_ref - r * ntx, cy_ref - r * nty, g_tool, ref2, ref3)
        vd, va = qd_l[k], qdd_l[k]
        if computed_torque:
            t1, t2, t3 = inv_dyn(
                *consts, y[0], y[1], y[2], y[3], y[4], y[5],
                va[0] + kp * (r1 - y[0]) + kd * (vd[0] - y[3]),
                va[1] + kp * (r2 - y[1]) + kd * (vd[1] - y[4]),
                va[2] + kp * (r3 - y[2]) + kd * (vd[2] - y[5]),
            )  # fmt: skip
        else:
            e = (r1 - y[0], r2 - y[1], r3 - y[2])
            if not saturated:  # conditional integration: no windup at the limits
                integ = [integ[i] + e[i] * dt for i in range(3)]
            ff = (
                inv_dyn(*consts, r1, r2, r3, vd[0], vd[1], vd[2], va[0], va[1], va[2])
                if feedforward
                else (0, 0, 0)
            )
            t1, t2, t3 = (
                ff[i] + kp_j[i] * e[i] + kd_j[i] * (vd[i] - y[3 + i]) + ki_j[i] * integ[i] for i in range(3)
            )
        u1, u2, u3 = t1, t2 + t3, t3  # motor forces of the relative joints
        s1 = min(max(u1, -lim1), lim1)
        s2 = min(max(u2, -lim2), lim2)
        s3 = min(max(u3, -lim3), lim3)
        saturated = s1 != u1 or s2 != u2 or s3 != u3
        y = plant.step_floats(y, (s1, s2, s3), dt, substeps)
        fn, _, _, cx, cy = plant.fast.observe(y)
        rows.append(
            (y[0], y[1], y[2], r1, r2, r3, s1, s2, s3, fn, bite, y[6], cx, cy, g_tool, correction,
             float(s1 != u1 or s2 != u2 or s3 != u3), float(sensed is not None and sensed.have))
        )  # fmt: skip
        ref2, ref3 = r2, r3
        if progress is not None and (k + 1) % 1000 == 0:
            progress(k + 1)
    a = np.array(rows, dtype=np.float64).reshape(n, 18)
    centres = a[:, 12:14]
    # Path error: where the tool touches the real wall (its point nearest to the tool's centre)
    # against where the plan wants it (the planned point carried onto the real wall).
    _, touch, _ = wall.closest(centres)
    _, wanted, _ = wall.closest(pts)
    est = _estimates(sensed.idx if sensed else [], sensed.rows if sensed else [], gam)
    return LoopLog(
        trajectory.t.copy(),
        a[:, 0:3].copy(),
        a[:, 3:6].copy(),
        a[:, 6:9].copy(),
        a[:, 9].copy(),
        a[:, 10].copy(),
        np.hypot(*(touch - wanted).T),
        a[:, 11].copy(),
        a[:, 16] > 0.5,
        a[:, 17] > 0.5,
        tuple(modes),
        a[:, 14].copy(),
        a[:, 15].copy(),
        *est,
        sensed.faults() if sensed is not None else {},
        touch,
    )


class _SensedCorrection:
    """The sensing's part of each control sample: point the mount, take the readings, ask the
    estimator every few samples, gate its answer against the drawing and low-pass the
    corrections of the tool's angle and of the wall's distance (see :class:`SensingLoop`)."""

    def __init__(self, sensing: SensingLoop, robot: RobotParams, pts: Array, dt: float) -> None:
        self.s = sensing
        sensing.array.reset()
        sensing.estimator.reset()
        self.alpha = 1.0 - math.exp(-dt / sensing.angle_time_constant)
        self.alpha_d = 1.0 - math.exp(-dt / sensing.distance_time_constant)
        self.look = max(0, round(sensing.look_ahead / dt))
        self.aims = pts.tolist()
        self.geo = sensing.array.geometry
        self.have = False
        self.rejected = 0
        self.target_dg = self.target_dd = self.corr_g = self.corr_d = 0.0
        self.w_g = self.w_d = 0.0
        self.idx: list[int] = []
        self.rows: list[tuple[bool, bool, float, float, float]] = []

    def step(
        self, k: int, t: float, joint_x: float, px: float, py: float, nx: float, ny: float, gamma: float
    ) -> tuple[float, float]:
        """Return the (angle [rad], distance [m]) corrections for sample k at time t [s]."""
        s = self.s
        # The servo swings the mount so that its bisector aims at the planned point a little
        # ahead (where the tool is going): the echoes then lie around the tool's track.
        ax, ay = self.aims[min(k + self.look, len(self.aims) - 1)]
        pose = ArrayPose(joint_x, math.atan2(ay - self.geo.a, ax - joint_x - self.geo.l0))
        readings = s.array.step(t, pose)
        if readings or k % s.estimate_every == 0:  # the estimator's clock needs no other ticks
            s.estimator.update(readings, t)
        if k % s.estimate_every == 0:
            est = s.estimator.estimate((px + 0.1 * nx, py + 0.1 * ny), (-nx, -ny))
            ok = est.valid and not est.stale  # a valid estimate is finite (WallEstimator)
            if ok:
                d_gamma = math.remainder(est.gamma - gamma, 2.0 * math.pi)
                d_wall = (px - est.point[0]) * nx + (py - est.point[1]) * ny
                if abs(d_gamma) <= s.max_angle and abs(d_wall) <= 2.0 * s.max_correction:
                    self.target_dg, self.target_dd, self.have = d_gamma, d_wall, True
                    # Trust each answer as far as its own uncertainty allows.
                    self.w_g = est.confidence
                    self.w_d = 1.0 / (1.0 + (est.sigma_distance / s.distance_sigma_ref) ** 2)
                else:
                    self.rejected += 1  # implausible against the drawing: keep the last correction
                    ok = False
            self.idx.append(k)
            self.rows.append(
                (ok, est.stale, *((est.point[0], est.point[1], est.gamma) if ok else (0.0, 0.0, 0.0)))
            )
        if self.have:
            # The estimate corrects the drawing: its difference from the drawing, low-passed,
            # turns the tool (tangent keeping, as in the paper) and moves the planned point.
            self.corr_g += self.alpha * self.w_g * (self.target_dg - self.corr_g)
            if s.correct_distance:
                d = self.corr_d + self.alpha_d * self.w_d * (self.target_dd - self.corr_d)
                self.corr_d = min(max(d, -s.max_correction), s.max_correction)
        return self.corr_g, self.corr_d

    def faults(self) -> dict[str, int]:
        return {**self.s.estimator.faults, "estimate_rejected": self.rejected}


def _estimates(
    idx: list[int], rows: list[tuple[bool, bool, float, float, float]], gam: Array
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.bool_], npt.NDArray[np.bool_], Array, Array]:
    """Return the estimator's answers as arrays, those not used replaced by the last used answer
    (before the first: zeros and the drawing's γ), so that no NaN is logged."""
    index = np.asarray(idx, dtype=np.int64)
    if not rows:
        return index, np.zeros(0, dtype=bool), np.zeros(0, dtype=bool), np.zeros((0, 2)), np.zeros(0)
    arr = np.array(rows, dtype=np.float64)
    valid, stale = arr[:, 0] > 0.5, arr[:, 1] > 0.5
    point, gamma = arr[:, 2:4].copy(), arr[:, 4].copy()
    last_p, last_g = np.zeros(2), float(gam[index[0]])
    for i in range(len(arr)):
        if valid[i]:
            last_p, last_g = point[i].copy(), float(gamma[i])
        else:
            point[i], gamma[i] = last_p, last_g
    return index, valid, stale, point, gamma
