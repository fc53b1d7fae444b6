"""A logged run replayed open-loop with scipy's DOP853 (rtol 1e-10) on the plant's right-hand
side, restarted at each sample from the replayed state with the logged motor forces: it follows
the log (written by the compiled loop's RK4 at 8 substeps) in contact, from several start times;
and plants changed in the friction's sign, the wall mode's coupling or the contact's damping do
not, so the replay would catch them."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from polishbot.control import PID
from polishbot.environment import Deviations, Surface
from polishbot.planning import Line, Path, PathLimits, plan_path
from polishbot.robot import RobotParams
from polishbot.sim.loop import LoopLog, run_closed_loop
from polishbot.sim.plant import ArmPlant, ContactParams, WallModeParams
from polishbot.sim.plant.arm import ARM, plant_state
from polishbot.sim.plant.arm import WALL as TABLE
from polishbot.sim.plant.contact import LinearParams

ROBOT = RobotParams()
WALL = Deviations(waviness_amplitude=0.0003, waviness_wavelength=0.05, seed=3).apply(Surface.shell(x0=0.5))
TRAJ = plan_path(Path((Line((0.8, 0.313), (0.86, 0.313)),)), [0.05], PathLimits(amax=1.0, jmax=20.0)).sample(
    1e-3
)
#: Replay tolerances over 150 samples (0.15 s): the log's own RK4 error at 8 substeps, measured,
#: is at most 1.1e-5 N and 1.5e-8 rad (at the default 1 substep: 1.8e-3 N and 1.7e-7 rad); the
#: changed plants below differ by 2.8 to 21 N.
TOL_FORCE = 5e-5  # [N]
TOL_Q = 5e-8  # [m, rad]


@pytest.fixture(scope="module")
def log() -> LoopLog:
    plant = ArmPlant(ROBOT, WALL, ContactParams(), WallModeParams())
    return run_closed_loop(ROBOT, WALL, TRAJ, PID(0.05, 20.0, 0.0, 1e-3, 20.0), plant=plant, substeps=8)


def replay(log: LoopLog, k0: int, n: int, plant: ArmPlant) -> tuple[float, float]:
    """Return the largest |ΔF_n| [N] and |Δq| over n samples from row k0."""
    assert log.qd is not None and log.wall_rate is not None
    y = plant_state(log.q[k0], log.qd[k0], log.wall_mode[k0], log.wall_rate[k0])
    worst_f = worst_q = 0.0
    for k in range(k0, k0 + n):
        u = log.u[k]
        sol = solve_ivp(lambda _t, s, u=u: plant.derivative(s, u), (0.0, 1e-3), y, method="DOP853",
                        rtol=1e-10, atol=1e-13)  # fmt: skip
        y = sol.y[:, -1]
        fn = plant.outputs(y)["fn"]
        worst_f = max(worst_f, abs(fn - log.normal_force[k + 1]))
        worst_q = max(worst_q, float(np.max(np.abs(y[:3] - log.q[k + 1]))))
    return worst_f, worst_q


@pytest.mark.parametrize("k0", [100, 600, 1100])
def test_the_log_replays_with_dop853_in_contact(log: LoopLog, k0: int) -> None:
    assert log.normal_force[k0] > 10.0  # in contact, pressed
    plant = ArmPlant(ROBOT, WALL, ContactParams(), WallModeParams())
    df, dq = replay(log, k0, 150, plant)
    assert df < TOL_FORCE and dq < TOL_Q, (df, dq)


@pytest.mark.parametrize("change", ["friction sign", "wall-mode coupling", "contact damping"])
def test_a_changed_plant_does_not_replay(log: LoopLog, change: str) -> None:
    plant = ArmPlant(ROBOT, WALL, ContactParams(), WallModeParams())
    if change == "friction sign":
        plant.params[ARM.mu] = -plant.params[ARM.mu]
    elif change == "wall-mode coupling":
        plant.tangents[:, TABLE.compliance] *= -1.0  # the force on the wall mode, sign flipped
    else:
        plant.law_params[LinearParams.c] *= 2.0
    df, dq = replay(log, 600, 150, plant)
    assert df > 10 * TOL_FORCE or dq > 10 * TOL_Q, (df, dq)
