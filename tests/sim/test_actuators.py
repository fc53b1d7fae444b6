"""The drives ([actuators]: polishbot.sim.plant.arm.delivered and stick_friction) against closed
forms, compiled and interpreted: the friction's bound, the slide sticking exactly below its
breakaway and then speeding up as (F − F_c)/c (1 − e^(−c t/M)), a sliding joint stopping when
the closed form says and staying, the wrist held on the forearm through the mass matrix, the current
loop's lag u (1 − e^(−ω t)) period after period, the ripple (1 + r sin(k q)); then the default
job on real drives; bad settings refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot.environment import Surface
from polishbot.errors import ParameterError
from polishbot.kernels import call
from polishbot.layout import new, unpack
from polishbot.robot import RobotParams, inverse_dynamics, motor_forces
from polishbot.sim.plant.actuators import ActuatorsConfig
from polishbot.sim.plant.arm import ARM, INPUTS, N_Y, ArmPlant, delivered, friction_bound, plant_state


@pytest.fixture(params=[True, False], ids=["compiled", "interpreted"])
def compiled(request: pytest.FixtureRequest) -> bool:
    return bool(request.param)


def test_the_friction_bound_is_static_at_rest_and_coulomb_when_sliding(compiled: bool) -> None:
    fc, fs, vs = 2.0, 3.0, 0.01

    def f(v: float) -> float:
        return float(call(friction_bound, v, fc, fs, vs, compiled=compiled))

    assert f(0.0) == fs
    assert f(-0.004) == f(0.004)
    assert f(0.2) == pytest.approx(fc, rel=1e-12)
    assert f(vs) == pytest.approx(fc + (fs - fc) * math.exp(-1.0), rel=1e-12)


def _plant(
    compiled: bool, coulomb: tuple[float, float, float], static: tuple[float, float, float] | None = None
) -> ArmPlant:
    acts = ActuatorsConfig(coulomb_friction=coulomb, static_friction=static or coulomb)
    return ArmPlant(RobotParams(), Surface.shell(), compiled=compiled, actuators=acts)


def _slide(
    compiled: bool, force: float, coulomb: float, periods: int, static: float | None = None, rate: float = 0.0
) -> tuple[float, float, float]:
    """Return the slide's rate and travel after ``periods`` ms under the motor force ``force``
    [N] from the rate ``rate``, and the arm's mass; the arm held level (the forearm and wrist
    motors hold its weight), far from the wall."""
    robot = RobotParams()
    plant = _plant(compiled, (coulomb, 0.0, 0.0), (static if static is not None else coulomb, 0.0, 0.0))
    q = np.array([0.2, 0.0, 0.0])
    hold = motor_forces(inverse_dynamics(robot, q, np.zeros(3), np.zeros(3)))
    u = np.array([force, hold[1], hold[2]])
    y = plant_state(q, (rate, 0.0, 0.0))
    for _ in range(periods):
        y = plant.step(y, u, 1e-3, substeps=3)
    return float(y[3]), float(y[0] - q[0]), robot.m1 + robot.m2 + robot.m3


def test_the_slide_sticks_below_its_breakaway_and_slides_as_the_closed_form_above(compiled: bool) -> None:
    fc, fs = 30.0, 39.0
    # Below Coulomb's, and between Coulomb's and the static friction, from rest: it does not move.
    for force in (0.8 * fc, 0.5 * (fc + fs), -0.99 * fs):
        rate, travel, _ = _slide(compiled, force, fc, 200, static=fs)
        assert abs(rate) < 1e-12 and abs(travel) < 1e-12
    # Above the breakaway it slides; once moving, Coulomb's: (F − F_c)/c (1 − e^(−c t/M)).
    rate, travel, mass = _slide(compiled, 2.0 * fc, fc, 200)
    c1 = RobotParams().c1
    t = 0.2
    want = (2.0 * fc - fc) / c1 * (1.0 - math.exp(-c1 * t / mass))
    assert rate == pytest.approx(want, rel=1e-3)
    rate, _, _ = _slide(compiled, 1.01 * fs, fc, 50, static=fs)
    assert rate > 0.0


def test_a_sliding_joint_comes_to_rest_when_the_closed_form_says_and_stays(compiled: bool) -> None:
    """No motor force: M v̇ = −c v − F_c stops at t* = (M/c) ln(1 + c v0/F_c), then sticks."""
    fc, v0 = 30.0, 0.05
    c1 = RobotParams().c1
    _, _, mass = _slide(compiled, 0.0, fc, 0)
    t_stop = mass / c1 * math.log(1.0 + c1 * v0 / fc)
    before, _, _ = _slide(compiled, 0.0, fc, math.floor(t_stop * 1e3) - 2, rate=v0)
    want = (v0 + fc / c1) * math.exp(-c1 * (math.floor(t_stop * 1e3) - 2) * 1e-3 / mass) - fc / c1
    assert before == pytest.approx(want, rel=1e-3, abs=1e-6) and before > 0.0
    after, travel, _ = _slide(compiled, 0.0, fc, math.ceil(t_stop * 1e3) + 50, rate=v0)
    assert after == 0.0 or abs(after) < 1e-12
    # The travel until it stopped: ∫v = (M/c)(v0 − c^{-1}... ) in closed form.
    want_travel = (mass / c1) * (v0 + fc / c1) * (1.0 - math.exp(-c1 * t_stop / mass)) - fc / c1 * t_stop
    assert travel == pytest.approx(want_travel, rel=1e-3)


def test_the_wrist_sticks_to_the_forearm_through_the_mass_matrix(compiled: bool) -> None:
    """A forearm torque turns the arm; the wrist's motor gives nothing, and its friction (on the
    joint relative to the forearm, coupled to the others by M) holds the wrist on the forearm
    while the torque it takes stays under its static friction, and lets it slip above."""
    robot = RobotParams()
    q = np.array([0.2, 0.3, 0.3])
    hold = motor_forces(inverse_dynamics(robot, q, np.zeros(3), np.zeros(3)))

    def run(static: float) -> np.ndarray:
        plant = _plant(compiled, (0.0, 0.0, 0.5 * static), (0.0, 0.0, static))
        u = np.array([hold[0], hold[1] + 3.0, 0.0])
        y = plant_state(q)
        for _ in range(100):
            y = plant.step(y, u, 1e-3, substeps=3)
        return y

    stuck = run(50.0)  # far above what it takes: the wrist rides the forearm
    # (to within what the forces change over one step, the friction held through it: O(h²))
    assert stuck[4] > 0.1 and abs(stuck[5] - stuck[4]) < 1e-4 * stuck[4]
    assert abs((stuck[2] - stuck[1]) - (q[2] - q[1])) < 1e-6
    slipping = run(0.01)  # the wrist's weight alone exceeds it
    assert abs(slipping[5] - slipping[4]) > 1e-3


def test_the_current_loop_lags_by_one_minus_e_to_the_minus_omega_t(compiled: bool) -> None:
    robot = RobotParams()
    bw = 200.0
    acts = ActuatorsConfig(torque_bandwidth_Hz=(bw, bw, bw))
    plant = ArmPlant(robot, Surface.shell(), compiled=compiled, actuators=acts)
    plant.inputs[INPUTS.torque_set] = 1.0  # (from rest: the delivered forces start at 0)
    u = np.array([10.0, 4.0, 1.0])
    y = plant_state([0.2, 0.0, 0.0])
    w = 2 * math.pi * bw
    for k in range(1, 6):
        y = plant.step(y, u, 1e-3, substeps=4)
        got = np.asarray(unpack(INPUTS, plant.inputs)["torque"])
        assert np.allclose(got, u * (1 - math.exp(-w * k * 1e-3)), rtol=1e-12)


def test_the_ripple_scales_the_force_by_one_plus_r_sin_kq(compiled: bool) -> None:
    P = new(ARM, actuated=1.0, ripple=(0.05, 0.02, 0.1), ripple_k=(2 * math.pi / 0.004, 50.0, 80.0),
            stribeck_v=(0.01, 0.01, 0.01))  # fmt: skip
    inputs = new(INPUTS)
    u = np.array([100.0, 5.0, 2.0])
    y = plant_state([0.0013, 0.4, 1.1])
    got = np.zeros(3)
    call(delivered, P, inputs, u, y, 0.0, np.zeros(3), got, compiled=compiled)
    q = (0.0013, 0.4, 1.1 - 0.4)
    k = (2 * math.pi / 0.004, 50.0, 80.0)
    want = [u[n] * (1 + (0.05, 0.02, 0.1)[n] * math.sin(k[n] * q[n])) for n in range(3)]
    assert np.allclose(got, want, rtol=1e-14)


def test_ideal_drives_deliver_the_command_itself(compiled: bool) -> None:
    P, inputs, u = new(ARM), new(INPUTS), np.array([1.0, 2.0, 3.0])
    got = np.zeros(3)
    call(delivered, P, inputs, u, np.zeros(N_Y), 0.0, np.zeros(3), got, compiled=compiled)
    assert np.array_equal(got, u)


def test_static_friction_below_coulomb_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"static_friction\[1\]"):
        ActuatorsConfig(coulomb_friction=(0.0, 2.0, 0.0), static_friction=(0.0, 1.5, 0.0))
    with pytest.raises(ParameterError, match=r"ripple_period\[0\]"):
        ActuatorsConfig(torque_ripple=(0.01, 0.0, 0.0))


@pytest.mark.slow
def test_real_drives_cost_force_accuracy_and_ideal_ones_are_the_ideal_cell() -> None:
    from polishbot.sim.job import run_job
    from polishbot.sim.job.scenario import Scenario, default_scenario_text

    base = Scenario.from_toml_text(default_scenario_text("ideal"), "default")

    def metrics(**kw: object) -> dict:  # type: ignore[type-arg]
        return run_job(base.model_copy(update={"actuators": base.actuators.replace(**kw)})).metrics

    ideal = metrics()
    assert ideal == run_job(base).metrics
    slow = metrics(torque_bandwidth_Hz=(50.0, 50.0, 50.0))
    fast = metrics(torque_bandwidth_Hz=(300.0, 300.0, 300.0))
    dry = metrics(coulomb_friction=(20.0, 2.0, 0.5), static_friction=(26.0, 2.6, 0.65))
    assert ideal["force_error_rms_N"] < fast["force_error_rms_N"] < slow["force_error_rms_N"]
    assert dry["status"] == "completed" and dry["path_error_rms_mm"] > ideal["path_error_rms_mm"]


@pytest.mark.parametrize("mode", [0, 1, 2])
def test_the_loops_feed_the_believed_coulomb_friction_forward(compiled: bool, mode: int) -> None:
    """Each motor adds F̂_c tanh(v_ref/v_s) to its law, the wrist's on its relative rate."""
    from polishbot.sim.loop.blocks.joints import joint_gains, joint_law

    robot = RobotParams()
    q0 = (0.2, 0.3, 0.5)
    fric, fv = (20.0, 2.0, 0.5), (0.01, 0.02, 0.03)
    plain = joint_gains(robot, 15.0, 1e-3, q0)
    fed = joint_gains(robot, 15.0, 1e-3, q0, fric, fv)
    c = np.array(robot.dynamics_constants)
    state = (0.2, 0.3, 0.5, 0.01, -0.02, 0.03)
    ref, rate, acc = (0.2001, 0.3002, 0.4998), (0.004, -0.03, 0.05), (0.1, 0.2, -0.3)

    def law(g: np.ndarray) -> tuple[float, ...]:
        return tuple(
            call(joint_law, mode, c, g, 0.0, 0.0, 0.0, False, *state, *ref, *rate, *acc, compiled=compiled)
        )

    a, b = law(plain), law(fed)
    want = (
        fric[0] * math.tanh(rate[0] / fv[0]),
        fric[1] * math.tanh(rate[1] / fv[1]),
        fric[2] * math.tanh((rate[2] - rate[1]) / fv[2]),
    )
    for n in range(3):  # the unsaturated motor forces
        assert b[3 + n] - a[3 + n] == pytest.approx(want[n], rel=1e-12, abs=1e-12)


@pytest.mark.slow
def test_feeding_the_friction_forward_helps_the_path_and_overdoing_it_hurts() -> None:
    from polishbot.sim.job import run_job
    from polishbot.sim.job.scenario import Scenario, default_scenario_text

    base = Scenario.from_toml_text(default_scenario_text("ideal"))
    dry = base.replace(
        actuators=base.actuators.replace(coulomb_friction=(40.0, 4.0, 1.0), static_friction=(52.0, 5.2, 1.3))
    )

    def path(ff: bool, error: float) -> float:
        sc = dry.replace(
            control=dry.control.replace(friction_feedforward=ff),
            model_error=dry.model_error.replace(friction=error),
        )
        m = run_job(sc).metrics
        assert m["status"] == "completed"
        return float(m["path_error_rms_mm"])

    none, exact, twice = path(False, 0.0), path(True, 0.0), path(True, -0.5)
    assert exact < none
    assert twice > exact  # (believing twice the real friction pushes the other way)
