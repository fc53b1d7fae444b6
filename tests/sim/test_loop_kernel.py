"""The closed loop (polishbot.sim.loop): the same kernels compiled and run by the interpreter
give the same jobs, every series of the log and every metric (to 1e-9: numba's and Python's
math functions may differ in the last bit on some hosts), for the controllers, joint laws,
sensing, the deputy body and an abort; and every whole-job case of the redesign's acceptance
(tools/results_unchanged.py) ends as it should."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from polishbot.control import HSIC
from polishbot.environment import Deviations, Surface
from polishbot.planning import Line, Path, PathLimits, plan_path
from polishbot.robot import RobotParams
from polishbot.sensing import ArrayGeometry, EstimatorConfig, RangefinderArray, SensorSpec, WallEstimator
from polishbot.sim.coverage import run_coverage
from polishbot.sim.coverage.passes import _run_pass
from polishbot.sim.job import JobResult, run_job
from polishbot.sim.job.scenario import Scenario, default_scenario_text, embedded_scenario_text
from polishbot.sim.loop import LoopLog, run_closed_loop
from polishbot.sim.loop import run as loop_run
from polishbot.sim.loop.blocks.supervisor import SupervisorLimits
from polishbot.sim.plant import ArmPlant

E_TH, DE_TH = (8.92, 2.97, 0.892, 0.0892), (5.0, 2.0, 0.5, 0.1)


BASE = Scenario.from_toml_text(default_scenario_text("ideal"))


def _scenario(feeds: tuple[float, ...] = (0.1, 0.15, 0.1), **sections: dict[str, object]) -> Scenario:
    """The default job at twice the feed (about 16 s simulated), sections overridden."""
    d = BASE.model_dump(exclude_none=True)
    d["planning"]["feeds_m_s"] = list(feeds)
    for name, values in sections.items():
        d[name] = {**d[name], **values}
    return Scenario.from_mapping(d)


def _interpreted(sc: Scenario) -> Scenario:
    return sc.model_copy(update={"simulation": sc.simulation.replace(kernels="interpreted")})


def _close(a: Any, b: Any, name: str) -> None:
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, name
        if a.dtype.kind == "f":
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12, equal_nan=True, err_msg=name)
        else:
            assert np.array_equal(a, b), name
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=1e-9, abs=1e-12, nan_ok=True), name
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), name
        for k in a:
            _close(a[k], b[k], f"{name}.{k}")
    elif isinstance(a, list | tuple) and a and isinstance(a[0], float):
        assert len(a) == len(b), name
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{name}[{i}]")
    elif dataclasses.is_dataclass(a) and not isinstance(a, type):
        for f in dataclasses.fields(a):
            _close(getattr(a, f.name), getattr(b, f.name), f"{name}.{f.name}")
    else:
        assert a == b, name


def _assert_same_log(ref: LoopLog, got: LoopLog) -> None:
    for f in dataclasses.fields(ref):
        _close(getattr(ref, f.name), getattr(got, f.name), f.name)


def _assert_same(ref: JobResult, got: JobResult) -> None:
    _assert_same_log(ref.log, got.log)
    _close(ref.metrics, got.metrics, "metrics")


CASES = {
    "default": {},
    "pid": {"control": {"controller": "pid"}},
    "extended-hsic, independent joint PID": {
        "control": {"controller": "extended-hsic", "joint_control": "pid"},
    },
    "hsic positional, pid+feedforward": {
        "control": {"joint_control": "pid+feedforward"},
        "control.hsic": {"form": "positional"},
    },
    "no sensing": {"sensing": {"enabled": False}},
    "interpreted": {"simulation": {"kernels": "interpreted"}},
    "queried every sample, the angle only": {"sensing": {"estimate_every": 1, "correct_distance": False}},
    "a step ridden through": {
        "deviations": {"step_height": 0.0015, "step_at": 0.8},
        "supervisor": {"enabled": False},
    },
    "a step stops the job": {"deviations": {"step_height": 0.0015, "step_at": 0.8}},
    # The wall 30 mm beyond the drawing at the pole, the sensors off: the joint's range stops the
    # approach; without the supervisor the target leaves the workspace; a short timeout first.
    "a joint limit": {"deviations": {"offset_x": -0.03}, "sensing": {"enabled": False}},
    "the workspace": {
        "deviations": {"offset_x": -0.03},
        "sensing": {"enabled": False},
        "supervisor": {"enabled": False},
    },
    "no contact in time": {
        "deviations": {"offset_x": -0.03},
        "sensing": {"enabled": False},
        "supervisor": {"approach_timeout_s": 0.5},
    },
}
WHAT = {"a step stops the job": "force", "a joint limit": "joint_limit", "the workspace": "workspace"}
WHAT["no contact in time"] = "no_contact"
# ExtendedHSIC over independent joint PID rings at 45 Hz on the near head (3.1 N RMS, 0.64 N of
# force error RMS over the whole pass): the chatter observer backs it off and, still ringing,
# stops it (docs/reproduction.md).
WHAT["extended-hsic, independent joint PID"] = "chatter"


def _sections(case: dict[str, dict[str, object]]) -> dict[str, dict[str, object]]:
    out: dict[str, dict[str, object]] = {}
    for key, values in case.items():
        if key == "control.hsic":
            out.setdefault("control", {})["hsic"] = {**BASE.control.gains("hsic").model_dump(), **values}
        else:
            out.setdefault(key, {}).update(values)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in CASES if n != "interpreted"])
def test_every_acceptance_case_ends_as_it_should(name: str) -> None:
    got = run_job(_scenario(**_sections(CASES[name])))
    if name in WHAT:
        assert got.log.status == "aborted" and got.log.abort_reason is not None
        assert got.log.abort_reason.what == WHAT[name]
    else:
        assert got.log.status == "completed", got.log.abort_reason
        assert got.metrics["force_error_rms_N"] < 2.0


#: The cases run both ways, at a faster feed (some 9 s simulated).
BOTH_WAYS = ["default", "extended-hsic, independent joint PID", "a step stops the job"]


@pytest.mark.slow
@pytest.mark.parametrize("name", BOTH_WAYS)
def test_a_job_interpreted_is_the_job_compiled(name: str) -> None:
    sc = _scenario((0.2, 0.3, 0.2), **_sections(CASES[name]))
    compiled, interpreted = run_job(sc), run_job(_interpreted(sc))
    _assert_same(interpreted, compiled)
    if name == "a step stops the job":  # (at this feed ExtendedHSIC over joint PID does not ring)
        assert compiled.log.abort_reason is not None and compiled.log.abort_reason.what == WHAT[name]


ROBOT = RobotParams()
LINE = plan_path(Path((Line((0.8, 0.313), (0.84, 0.313)),)), [0.02], PathLimits(amax=1.0, jmax=20.0))


@pytest.mark.slow
@pytest.mark.parametrize("limits", [False, True], ids=["free", "a force limit"])
def test_a_pass_without_approach_or_retract_is_the_same_either_way(
    limits: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The planar study: against the wall from the start, the array and the estimator asked every
    sample (the angle only), on a wavy wall off its drawing, the three sensors at their own rates
    and latencies (one of none: delivered as taken, out of order) through a blackout; a force
    limit below the set point stops the pass (no retract: the log ends there). Without the limit,
    the kernel's log is made room for as it fills (no spare rows)."""
    if not limits:
        monkeypatch.setattr(loop_run, "SPARE_ROWS", 0)
    drawn = Surface.shell(x0=0.5)
    real = Deviations(offset_y=0.0015, waviness_amplitude=3e-4).apply(drawn)
    lim = SupervisorLimits(15.0, 0.003, 0.35, 0.5, (ROBOT.d1_range, ROBOT.theta2_range, ROBOT.theta3_range))
    logs = []
    for compiled in (False, True):
        sensing = (
            RangefinderArray(
                real,
                ArrayGeometry(l0=0.25),
                (
                    SensorSpec(rate_hz=50.0),
                    SensorSpec(rate_hz=70.0, latency=0.0, dropout=0.1),
                    SensorSpec(rate_hz=40.0, latency=0.03, spike=0.2),
                ),
                seed=1,
                blackouts=[(0.6, 0.8)],
            ),
            WallEstimator(EstimatorConfig(window_time=6.0, max_points=1500), initial_gamma=0.0),
        )
        logs.append(
            run_closed_loop(
                ROBOT,
                real,
                LINE.sample(1e-3),
                HSIC(0.05, 20.0, 0.0, 1e-3, 20.0, E_TH, DE_TH),
                plant=ArmPlant(ROBOT, real),
                sensing=sensing,
                limits=lim if limits else None,
                compiled=compiled,
            )
        )
    _assert_same_log(*logs)
    assert (logs[1].status == "aborted") == limits


FULL = Scenario.from_toml_text(embedded_scenario_text("full-coverage"))
SMALL = FULL.model_copy(
    update={
        "shell": FULL.shell.replace(radius_m=0.1, cylinder_length_m=0.02, x0_m=0.6),
        "deputy": FULL.deputy.replace(speed_max_rad_s=4.0, accel_max_rad_s2=8.0, jerk_max_rad_s3=80.0),
        "coverage": FULL.coverage.replace(
            target=None, target_depth_um=None, pitch_m=0.06, surface_speed_m_s=0.4
        ),
    }
)


@pytest.mark.slow
def test_the_spiral_with_the_deputy_body_is_the_same_either_way() -> None:
    """The deputy body turning a small shell under the tool's friction."""
    ref, got = run_coverage(_interpreted(SMALL)), run_coverage(SMALL)
    assert got.passes[0].log.deputy is not None
    _assert_same(ref.passes[0], got.passes[0])


@pytest.mark.slow
def test_a_meridian_on_a_force_profile_is_the_same_either_way() -> None:
    """A meridian pass whose set point follows the radius (the scheduled force)."""
    cov = FULL.coverage.replace(
        strategy="meridians", meridian_force="scheduled", target=None, target_depth_um=None
    )
    sc = SMALL.model_copy(update={"coverage": cov})
    ref, got = _run_pass((_interpreted(sc), 1, None, None)), _run_pass((sc, 1, None, None))
    assert np.ptp(got.log.force_ref) > 1.0
    _assert_same(ref, got)
