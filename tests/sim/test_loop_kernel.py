"""The compiled loop (polishbot.sim._loop_kernel) against the interpreter's blocks, its reference:
each port on random inputs, and whole jobs bit for bit, every series of the log and every metric,
for every controller, joint law, phase and abort, with and without sensing and the deputy body."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from polishbot.control import HSIC, PID, ExtendedHSIC
from polishbot.environment import Deviations, Surface
from polishbot.planning import Line, Path, PathLimits, plan_path
from polishbot.robot import RobotParams
from polishbot.sensing import ArrayGeometry, EstimatorConfig, RangefinderArray, SensorSpec, WallEstimator
from polishbot.sim import _loop_kernel as lk
from polishbot.sim import compiled_loop
from polishbot.sim.loop.blocks import SupervisorLimits
from polishbot.sim.loop.blocks.tracker import Track, TrackParams
from polishbot.sim.loop import LoopLog, run_closed_loop
from polishbot.sim.compiled_loop import _track_arrays, controller_arrays
from polishbot.sim.coverage import _run_pass, run_coverage
from polishbot.sim.job import JobResult, run_job
from polishbot.sim.plant import ArmPlant
from polishbot.sim.job.scenario import Scenario, default_scenario_text, embedded_scenario_text

E_TH, DE_TH = (8.92, 2.97, 0.892, 0.0892), (5.0, 2.0, 0.5, 0.1)

CONTROLLERS = [
    PID(6.9, 1030.0, 0.005, 1e-3, 20.0),
    PID(6.9, 1030.0, 0.005, 1e-3, 2.0, anti_windup=True, derivative_filter=0.003),
    HSIC(6.5, 165.0, 0.01, 1e-3, 20.0, E_TH, DE_TH),
    HSIC(6.5, 165.0, 0.01, 1e-3, 20.0, E_TH, DE_TH, form="incremental"),
    HSIC(
        6.5,
        165.0,
        0.01,
        1e-3,
        3.0,
        E_TH,
        (5000.0, 2000.0, 500.0, 100.0),
        rate="per_second",
        derivative="per_sample",
        integrate="in_pid_mode",
        clamp="none",
        first_difference="zero",
    ),
    ExtendedHSIC(9.2, 636.0, 0.0, 1e-3, 20.0, E_TH, DE_TH, memory_gain=0.2, inhibit_samples=5),
    ExtendedHSIC(
        9.2,
        636.0,
        0.02,
        1e-3,
        5.0,
        E_TH,
        DE_TH,
        gains={"pd": (3.0, 0.0, 0.05), "p": (1.5, 0.0, 0.0)},
        memory_gain=0.5,
        memory_decay=0.3,
        inhibit_samples=2,
        derivative="per_sample",
        clamp="none",
    ),
]


@pytest.mark.parametrize("controller", CONTROLLERS, ids=lambda c: type(c).__name__)
def test_the_controllers_port_gives_the_classs_output_and_mode_bit_for_bit(controller) -> None:  # type: ignore[no-untyped-def]
    """A random error sequence (steps, ramps, noise, a NaN, a reset): every output, mode and the
    fault count equal."""
    arrays = controller_arrays(controller)
    assert arrays is not None
    cp, cs = arrays
    rng = np.random.default_rng(11)
    errors = np.concatenate([rng.normal(0, 3, 300), np.linspace(12, -12, 200), rng.normal(0, 0.05, 300)])
    errors[400] = math.nan
    controller.reset()
    for i, e in enumerate(errors):
        if i == 600:
            controller.reset()
            lk.ctrl_reset(cp, cs)
        want = controller.update(float(e))
        got = lk.ctrl_update(cp, cs, float(e))
        assert got == want, (i, e)
        assert lk.MODE_NAMES[int(cs[lk.S_MODE])] == controller.mode, i
    assert int(cs[lk.S_FAULTS]) == controller.faults


def test_a_subclassed_controller_has_no_port_and_runs_in_the_interpreter() -> None:
    class Mine(HSIC):
        pass

    assert controller_arrays(Mine(6.5, 165.0, 0.0, 1e-3, 20.0, E_TH, DE_TH)) is None


def test_the_tracks_port_gives_the_tracks_state_and_output_bit_for_bit() -> None:
    """Estimates that agree, disagree (held, then a restart on them), authoritative ones that
    override, snaps, the spacing rule and a rate-limited output: the whole state equal after
    every call."""
    params = TrackParams(0.05, 0.5, 5.0, 3e-4, max_rate=0.05, reset_after=4, reset_span=0.004)
    track = Track(params, 1e-3)
    tp, ts, held = _track_arrays(track)
    rng = np.random.default_rng(5)
    s, wall = 0.0, 0.0
    for i in range(3000):
        s += 1e-3 * rng.uniform(0.2, 1.5)
        if i % 500 == 0:
            wall += rng.choice([-0.02, 0.03])  # a step: held, then restarted on
        kind = rng.integers(0, 10)
        z = wall + rng.normal(0, 3e-4) + (0.01 if kind == 0 and i < 1500 else 0.0)  # outliers
        sigma = float(rng.uniform(1e-4, 1e-3))
        if kind == 1 and i < 1500:  # then only the estimates: steps restart the track
            want = track.update(s, z, sigma, authoritative=True)
            got = lk.track_update(tp, ts, held, s, z, sigma, True)
        elif kind == 2 and i % 7 == 0:
            track.snap(s, z, sigma)
            lk.track_snap(tp, ts, s, z, sigma)
            want = got = True
        else:
            want = track.update(s, z, sigma)
            got = lk.track_update(tp, ts, held, s, z, sigma, False)
        assert got == want, i
        assert lk.track_step(tp, ts, s) == track.step(s), i
        state = (track.value, track.slope, track.p00, track.p01, track.p11, track.s_last, track.output)
        assert tuple(ts[: lk.V_OUT + 1]) == state, i
        assert (ts[lk.V_ACC], ts[lk.V_REJ], ts[lk.V_RESETS]) == (track.accepted, track.rejected, track.resets)
        assert int(ts[lk.V_HELD]) == len(track._held), i
    assert track.resets > 0 and track.rejected > 0


BASE = Scenario.from_toml_text(default_scenario_text())


def _scenario(**sections: dict[str, object]) -> Scenario:
    """The default job at twice the feed (about 13 s simulated), sections overridden."""
    d = BASE.model_dump(exclude_none=True)
    d["planning"]["feeds_m_s"] = [0.1, 0.15, 0.1]
    for name, values in sections.items():
        d[name] = {**d[name], **values}
    return Scenario.from_mapping(d)


@pytest.fixture
def kernel_runs(monkeypatch: pytest.MonkeyPatch) -> list[bool]:
    """Record each pass run_compiled took (True) or handed back to the interpreter (False)."""
    runs: list[bool] = []
    real = compiled_loop.run_compiled

    def spy(p):  # type: ignore[no-untyped-def]
        out = real(p)
        runs.append(out is not None)
        return out

    monkeypatch.setattr(compiled_loop, "run_compiled", spy)
    return runs


@pytest.fixture
def estimator_in_kernel(monkeypatch: pytest.MonkeyPatch) -> list[bool]:
    """Record, for each compiled pass with sensing, whether the kernel ran the estimator itself."""
    seen: list[bool] = []
    real = compiled_loop._estimator_arrays

    def spy(p, K):  # type: ignore[no-untyped-def]
        out = real(p, K)
        if p.sense is not None:
            seen.append(bool(K[lk.K_EST]))
        return out

    monkeypatch.setattr(compiled_loop, "_estimator_arrays", spy)
    return seen


def _reference(sc: Scenario) -> Scenario:
    return sc.model_copy(update={"simulation": sc.simulation.replace(loop="reference")})


def _both(sc: Scenario) -> tuple[JobResult, JobResult]:
    return run_job(_reference(sc)), run_job(sc)


def _assert_same_log(ref: LoopLog, got: LoopLog) -> None:
    for f in dataclasses.fields(ref):
        a, b = getattr(ref, f.name), getattr(got, f.name)
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and a.shape == b.shape, f.name
            assert np.array_equal(a, b, equal_nan=True), f.name
        else:
            assert a == b, f.name


def _assert_same(ref: JobResult, got: JobResult) -> None:
    _assert_same_log(ref.log, got.log)
    assert ref.metrics == got.metrics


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
    "the numpy estimator (replayed in Python)": {"simulation": {"estimator": "reference"}},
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


def _sections(case: dict[str, dict[str, object]]) -> dict[str, dict[str, object]]:
    out: dict[str, dict[str, object]] = {}
    for key, values in case.items():
        if key == "control.hsic":
            out.setdefault("control", {})["hsic"] = {**BASE.control.hsic.model_dump(), **values}
        else:
            out.setdefault(key, {}).update(values)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
def test_a_job_on_the_compiled_loop_logs_the_references_bits(
    name: str, kernel_runs: list[bool], estimator_in_kernel: list[bool]
) -> None:
    ref, got = _both(_scenario(**_sections(CASES[name])))
    assert kernel_runs == [True]
    sensing = CASES[name].get("sensing", {}).get("enabled", True)
    assert estimator_in_kernel == ([not name.startswith("the numpy")] if sensing else [])
    _assert_same(ref, got)
    if name in WHAT:
        assert got.log.status == "aborted" and got.log.abort_reason is not None
        assert got.log.abort_reason.what == WHAT[name]


ROBOT = RobotParams()
LINE = plan_path(Path((Line((0.8, 0.313), (0.84, 0.313)),)), [0.02], PathLimits(amax=1.0, jmax=20.0))


@pytest.mark.slow
@pytest.mark.parametrize("limits", [False, True], ids=["free", "a force limit"])
def test_a_pass_without_approach_or_retract_logs_the_references_bits(
    limits: bool, kernel_runs: list[bool], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The planar study: against the wall from the start, the array and the estimator asked every
    sample (the angle only), on a wavy wall off its drawing, the three sensors at their own rates
    and latencies (one of none: delivered as taken, out of order) through a blackout; a force
    limit below the set point stops the pass (no retract: the log ends there). Without the limit,
    the kernel's log is made room for as it fills (no spare rows)."""
    if not limits:
        monkeypatch.setattr(compiled_loop, "SPARE_ROWS", 0)
    drawn = Surface.shell(x0=0.5)
    real = Deviations(offset_y=0.0015, waviness_amplitude=3e-4).apply(drawn)
    lim = SupervisorLimits(15.0, 0.003, 0.35, 0.5, (ROBOT.d1_range, ROBOT.theta2_range, ROBOT.theta3_range))
    logs = []
    for kernel in (False, True):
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
                kernel=kernel,
            )
        )
    assert kernel_runs == [True]
    _assert_same_log(*logs)
    assert (logs[1].status == "aborted") == limits


FULL = Scenario.from_toml_text(embedded_scenario_text("full-coverage"))
SMALL = FULL.model_copy(
    update={
        "shell": FULL.shell.replace(radius_m=0.12, cylinder_length_m=0.05, x0_m=0.6),
        "coverage": FULL.coverage.replace(
            target=None, target_depth_um=None, pitch_m=0.06, surface_speed_m_s=0.1
        ),
    }
)


@pytest.mark.slow
def test_the_spiral_with_the_deputy_body_logs_the_references_bits(kernel_runs: list[bool]) -> None:
    """The deputy body turning a small shell under the tool's friction (41 s simulated)."""
    ref, got = run_coverage(_reference(SMALL)), run_coverage(SMALL)
    assert kernel_runs == [True]
    assert got.passes[0].log.deputy is not None
    _assert_same(ref.passes[0], got.passes[0])


@pytest.mark.slow
def test_a_meridian_on_a_force_profile_logs_the_references_bits(kernel_runs: list[bool]) -> None:
    """A meridian pass whose set point follows the radius (the scheduled force)."""
    cov = FULL.coverage.replace(
        strategy="meridians", meridian_force="scheduled", target=None, target_depth_um=None
    )
    sc = SMALL.model_copy(update={"coverage": cov})
    ref, got = _run_pass((_reference(sc), 1, None, None)), _run_pass((sc, 1, None, None))
    assert kernel_runs == [True]
    assert np.ptp(got.log.force_ref) > 1.0
    _assert_same(ref, got)
