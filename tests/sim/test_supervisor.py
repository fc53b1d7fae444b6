"""The supervisor: each limit on both sides of its boundary, interpreted and compiled; and in
the job, each limit stops it with a retract, the run folder is still written, the exit code is 3
and the reason is one line on stderr; a completed job exits 0."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest

from polishbot.cli.main import main
from polishbot.sim.loop.blocks.supervisor import Supervisor, SupervisorLimits

FAST = """seed = 1
[planning]
feeds_m_s = [0.2, 0.3, 0.2]
"""

#: One way to make each limit bite on the fast default job, and the reason expected.
LIMITS = {
    "force": ("[supervisor]\nforce_max_N = 21.0\n", "force"),
    # A 2 mm step toward the tool (a weld seam) at 0.6 m; the force limit set out of the way. (A
    # limit below the pad's compression at F_d, 0.4 mm, is refused before the work.)
    "penetration": (
        "[supervisor]\npenetration_max_m = 0.0006\nforce_max_N = 500.0\n"
        "[deviations]\nstep_height = 0.002\nstep_at = 0.6\nstep_width = 0.002\n",
        "penetration",
    ),
    "tool_angle": ("[supervisor]\ntool_angle_max_rad = 0.002\n", "tool_angle"),
    "joint_limit": ("[supervisor]\njoint_margin = [0.002, 0.5, 0.005]\n", "joint_limit"),
    # The wall 12 mm beyond its drawing, the approach looking 5 mm past it (within the stroke).
    "no_contact": (
        "[sensing]\nenabled = false\n[approach]\noverrun_m = 0.005\n[deviations]\noffset_x = -0.012\n",
        "no_contact",
    ),
    "contact_lost": (
        "[supervisor]\ncontact_loss_max_s = 0.01\n[deviations]\nstep_height = -0.003\nstep_at = 0.6\n"
        "step_width = 0.002\n",
        "contact_lost",
    ),
}


@pytest.mark.parametrize("limit", list(LIMITS))
def test_each_limit_retracts_and_exits_3_with_the_folder_written(
    limit: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    extra, what = LIMITS[limit]
    cfg = tmp_path / "job.toml"
    cfg.write_text(FAST + extra)
    out = tmp_path / "run"
    code = main(["simulate", "--config", str(cfg), "--out", str(out), "--json"])
    captured = capsys.readouterr()
    assert code == 3, captured.err
    summary = json.loads(captured.out)
    assert summary["status"] == "aborted"
    assert summary["abort_reason"]["what"] == what
    lines = [ln for ln in captured.err.splitlines() if ln.startswith("polishbot: aborted")]
    assert len(lines) == 1 and summary["abort_reason"]["message"] in lines[0]
    for name in ("summary.json", "timeseries.parquet", "report.html", "scenario.toml"):
        assert (out / name).exists()
    report = (out / "report.html").read_text()
    assert "ABORTED" in report
    # The summary's row gives the reason's fields by name, not a Python dict's repr.
    assert f"<th>abort_reason</th><td class='num'>what: {what}; message: " in report
    assert "{&#x27;" not in report
    import pyarrow.parquet as pq

    ts = pq.read_table(out / "timeseries.parquet").to_pydict()
    assert ts["phase"][-1] == "retract"  # the log goes up to the end of the retract
    if what == "no_contact":
        assert summary["polished_fraction"] == 0.0 and summary["force_peak_N"] == 0.0
    assert ts["normal_force_N"][-1] == 0.0  # off the wall
    assert summary["force_peak_N"] == pytest.approx(max(ts["normal_force_N"]))


def test_a_completed_job_exits_0_and_says_so(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = tmp_path / "job.toml"
    cfg.write_text(FAST)
    assert main(["simulate", "--config", str(cfg), "--out", str(tmp_path / "run"), "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert summary["status"] == "completed" and summary["abort_reason"] is None
    assert "polishbot: completed" in captured.err
    assert summary["force_peak_N"] <= 2.0 * 20.0  # four times the default feed


# ---- every limit on both sides of its boundary, interpreted and compiled ------------------------
#
# The limits are chosen exact in binary (so that each boundary is a float, with no rounding in
# `lo + margin`), and each test names the value at which the limit must trip and the nearest one
# at which it must not. `compiled` runs `supervise` as numba compiles it (the loop's kernel runs
# the same function), else in the interpreter.

LIM = SupervisorLimits(
    force_max=40.0, penetration_max=0.001953125, tool_angle_max=0.25, contact_loss_s=0.0625,
    joint_ranges=((0.0, 1.5), (-1.25, 1.5), (-3.5, 0.5)), joint_margin=(0.125, 0.0625, 0.25),
    workspace_x=(0.375, 1.75), workspace_y=(0.0, 0.3125), approach_timeout_s=0.5,
    horizon=0.01, guard=0.85, dt=0.001,
)  # fmt: skip
#: Inside every limit.
OK = {
    "t": 0.0, "phase": "polish", "q": (0.75, 0.5, -1.0), "fn": 20.0, "penetration": 0.0005,
    "tool_angle_error": 0.0, "cx": 1.0, "cy": 0.25, "s": 0.1, "touched": True, "phase_time": 0.0,
}  # fmt: skip
UP, DOWN = math.inf, -math.inf


def _next(x: float, toward: float) -> float:
    return math.nextafter(x, toward)


@pytest.fixture(params=[False, True], ids=["interpreted", "compiled"])
def compiled(request: pytest.FixtureRequest) -> bool:
    return bool(request.param)


def _step(sup: Supervisor, **values: object) -> str | None:
    """Return what ``sup`` reports at one sample of ``OK`` with ``values`` changed (None: nothing)."""
    reason = sup.step(**{**OK, **values})  # type: ignore[arg-type]
    return None if reason is None else reason.what


def _verdict(compiled: bool, **values: object) -> str | None:
    """Return what a fresh supervisor reports at its first sample."""
    return _step(Supervisor(LIM, compiled), **values)


def test_the_nominal_sample_is_inside_every_limit(compiled: bool) -> None:
    assert _verdict(compiled) is None


def test_the_force_trips_just_above_its_limit_and_not_at_it(compiled: bool) -> None:
    # No history, so no rise: only the plain limit F > 40 N.
    assert _verdict(compiled, fn=40.0) is None
    assert _verdict(compiled, fn=_next(40.0, UP)) == "force"


def _after(sup: Supervisor, forces: list[float]) -> None:
    """Feed ``sup`` the forces one sample each (1 ms apart), none of them a violation."""
    for k, f in enumerate(forces):
        assert _step(sup, t=k * 1e-3, fn=f) is None, (k, f)


def test_the_predictive_trip_fires_below_the_limit_by_the_horizons_rise(compiled: bool) -> None:
    # Ten samples (the 10 ms horizon) at 30 N, then F: the rise over the horizon is (F − 30)/0.01
    # N/s, and the trip fires above 0.85·40 = 34 N when F + rise·0.01 = 2F − 30 > 40, i.e. F > 35.
    for f, expected in ((35.5, "force"), (34.5, None)):
        sup = Supervisor(LIM, compiled)
        _after(sup, [30.0] * 10)
        assert _step(sup, t=0.01, fn=f) == expected, f
    # The rise is over the horizon's ten samples, not over the last one: a one-sample rise of
    # 4.5 N would be 4500 N/s (34.5 + 45 > 40), which the limit must not take.


def test_the_predictive_trip_waits_for_the_guard(compiled: bool) -> None:
    # A rise of 3400 N/s (F + 34 > 40) trips above the guard's 34 N only.
    for f, expected in ((34.0, None), (_next(34.0, UP), "force")):
        sup = Supervisor(LIM, compiled)
        _after(sup, [0.0] * 10)
        assert _step(sup, t=0.01, fn=f) == expected, f


def test_the_rise_is_taken_from_the_oldest_force_of_the_ring_once_it_has_wrapped(compiled: bool) -> None:
    # 10 samples at 30 N, then 20 at 33 N (the ring wrapped twice): the oldest force is 33 N, so F
    # trips where F + (F − 33) > 40, F > 36.5. Measured from a stale 30 N, F = 36 would trip too.
    for f, expected in ((37.0, "force"), (36.0, None)):
        sup = Supervisor(LIM, compiled)
        _after(sup, [30.0] * 10 + [33.0] * 20)
        assert _step(sup, t=0.03, fn=f) == expected, f


def test_the_rise_before_the_ring_fills_is_taken_from_its_first_force(compiled: bool) -> None:
    # 33 N, then 34 N, then F: the rise is (F − 33)/0.002 N/s, the prediction F + 5(F − 33), which
    # passes 40 N above F = 34.17. From the second force (34 N) it would pass it above 34.8 N.
    for f, expected in ((34.3, "force"), (34.05, None)):
        sup = Supervisor(LIM, compiled)
        _after(sup, [33.0, 34.0])
        assert _step(sup, t=0.002, fn=f) == expected, f


def test_the_penetration_trips_just_beyond_its_limit(compiled: bool) -> None:
    assert _verdict(compiled, penetration=0.001953125) is None
    assert _verdict(compiled, penetration=_next(0.001953125, UP)) == "penetration"


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["positive", "negative"])
def test_the_tool_angle_trips_beyond_its_limit_either_way(compiled: bool, sign: float) -> None:
    assert _verdict(compiled, tool_angle_error=sign * 0.25) is None
    assert _verdict(compiled, tool_angle_error=sign * _next(0.25, UP)) == "tool_angle"
    # Off the wall the contact gives no direction: no angle is checked.
    assert _verdict(compiled, tool_angle_error=sign * 1.0, fn=0.0) is None


#: Each joint's (low + margin, high − margin): 0.125..1.375, −1.1875..1.4375, −3.25..0.25.
BOUNDS = [(0.125, 1.375), (-1.1875, 1.4375), (-3.25, 0.25)]


@pytest.mark.parametrize("joint", [0, 1, 2], ids=["d1", "theta2", "theta3"])
@pytest.mark.parametrize("end", ["low", "high"])
def test_each_joint_trips_past_its_margin_at_each_end(compiled: bool, joint: int, end: str) -> None:
    edge = BOUNDS[joint][0 if end == "low" else 1]
    outward = DOWN if end == "low" else UP
    for value, expected in ((edge, None), (_next(edge, outward), "joint_limit")):
        q = list(OK["q"])  # type: ignore[call-overload]
        q[joint] = value
        sup = Supervisor(LIM, compiled)
        reason = sup.step(**{**OK, "q": tuple(q)})  # type: ignore[arg-type]
        assert (None if reason is None else reason.what) == expected, value
        if reason is not None:
            assert reason.message.startswith(f"joint {('d1', 'theta2', 'theta3')[joint]} = ")


@pytest.mark.parametrize(
    ("key", "edge", "outward"),
    [("cx", 0.375, DOWN), ("cx", 1.75, UP), ("cy", 0.0, DOWN), ("cy", 0.3125, UP)],
    ids=["x low", "x high", "y low", "y high"],
)
def test_each_edge_of_the_workspace_trips_just_outside(
    compiled: bool, key: str, edge: float, outward: float
) -> None:
    assert _verdict(compiled, **{key: edge}) is None
    assert _verdict(compiled, **{key: _next(edge, outward)}) == "workspace"


def test_the_contact_lost_trips_after_its_time_and_not_at_it(compiled: bool) -> None:
    # Off the wall from t = 1 s: lost for 0.0625 s at t = 1.0625 (not more), then for more.
    for t, expected in ((1.0625, None), (_next(1.0625, UP), "contact_lost")):
        sup = Supervisor(LIM, compiled)
        assert _step(sup, t=1.0, fn=0.0) is None
        assert _step(sup, t=t, fn=0.0) == expected, t


def test_a_touch_restarts_the_contact_losss_clock(compiled: bool) -> None:
    sup = Supervisor(LIM, compiled)
    assert _step(sup, t=1.0, fn=0.0) is None
    assert _step(sup, t=1.05, fn=5.0) is None  # back on the wall: the clock stops
    assert _step(sup, t=1.0625, fn=0.0) is None  # lost again from here
    assert _step(sup, t=1.125, fn=0.0) is None  # 0.0625 s, not more
    assert _step(sup, t=_next(1.125, UP), fn=0.0) == "contact_lost"


def test_the_contact_lost_counts_only_while_polishing_after_the_touch(compiled: bool) -> None:
    for values in ({"touched": False}, {"phase": "approach"}, {"phase": "retract"}):
        sup = Supervisor(LIM, compiled)
        assert _step(sup, t=1.0, fn=0.0, **values) is None
        assert _step(sup, t=2.0, fn=0.0, **values) is None, values


def test_the_approach_times_out_after_its_limit_and_not_at_it(compiled: bool) -> None:
    assert _verdict(compiled, phase="approach", fn=0.0, phase_time=0.5) is None
    assert _verdict(compiled, phase="approach", fn=0.0, phase_time=_next(0.5, UP)) == "no_contact"
    # Only the approach has a timeout.
    assert _verdict(compiled, phase="polish", phase_time=100.0) is None


def test_the_retract_is_not_checked_and_a_violation_is_reported_once(compiled: bool) -> None:
    assert _verdict(compiled, phase="retract", fn=1e3, penetration=1.0) is None
    sup = Supervisor(LIM, compiled)
    assert _step(sup, fn=50.0) == "force"
    assert _step(sup, t=0.001, fn=60.0, penetration=1.0) is None  # reported already
    assert sup.force_peak == 60.0  # the peak is kept all the same


def test_the_first_violated_limit_in_order_is_the_one_reported(compiled: bool) -> None:
    every = {"fn": 50.0, "penetration": 1.0, "tool_angle_error": 1.0, "q": (2.0, 2.0, 2.0), "cx": 5.0}
    assert _verdict(compiled, **every) == "force"
    assert _verdict(compiled, **{**every, "fn": 20.0}) == "penetration"
    assert _verdict(compiled, **{**every, "fn": 20.0, "penetration": 0.0}) == "tool_angle"


def test_the_rise_is_taken_from_the_force_a_horizon_ago_on_a_ramp(compiled: bool) -> None:
    # 10 samples at 30 N, then a ramp of 0.1 N a sample to 32 N (k = 29), then F at k = 30: the
    # force a horizon (10 samples) ago is 31.1 N, so F trips where F + (F − 31.1) > 40, F > 35.55.
    # From the last force (32 N) it would trip only above 36 N.
    ramp = [30.0] * 10 + [30.0 + 0.1 * (k - 9) for k in range(10, 30)]
    for f, expected in ((35.8, "force"), (35.3, None)):
        sup = Supervisor(LIM, compiled)
        _after(sup, ramp)
        assert _step(sup, t=0.03, fn=f) == expected, f


def test_a_horizon_shorter_than_a_sample_keeps_the_last_force(compiled: bool) -> None:
    # horizon 0.4 ms at dt 1 ms: a ring of one force. After 30 N and 35 N, F is predicted at
    # F + 0.4·(F − 35) N, past 40 N above F = 38.57. A ring of two would take the rise from
    # 30 N over 2 ms, F + 0.2·(F − 30), past 40 N above F = 38.33.
    short = dataclasses.replace(LIM, horizon=0.0004)
    for f, expected in ((38.7, "force"), (38.45, None)):
        sup = Supervisor(short, compiled)
        _after(sup, [30.0, 35.0])
        assert _step(sup, t=0.002, fn=f) == expected, f


def test_a_light_touch_is_contact(compiled: bool) -> None:
    sup = Supervisor(LIM, compiled)
    assert _step(sup, t=1.0, fn=0.0) is None
    assert _step(sup, t=1.05, fn=0.5) is None  # half a newton: on the wall, the clock stops
    assert _step(sup, t=1.1, fn=0.0) is None  # lost again from here: 0.0625 s is not past
    assert _step(sup, t=1.15, fn=0.0) is None


def test_the_reason_tells_what_when_where_and_the_values(compiled: bool) -> None:
    """Each limit's reason: its name, the time, the tool centre and arc length given, and a
    sentence with the values that tripped it and the limit."""
    cases = [
        ({"fn": 45.0}, "force", ["contact force 45 N", "its limit 40 N"]),
        ({"penetration": 0.003}, "penetration", ["3 mm into the wall", "beyond 1.953 mm"]),
        ({"tool_angle_error": -0.5}, "tool_angle", ["28.65° off the wall's normal", "(limit 14.32°)"]),
        ({"q": (0.75, 1.5, -1.0)}, "joint_limit", ["joint theta2 = 1.5 outside [-1.1875, 1.4375]"]),
        ({"cx": 2.0, "cy": 0.2}, "workspace", ["the tool centre (2, 0.2) m left the workspace"]),
        ({"phase": "approach", "fn": 0.0, "phase_time": 0.75}, "no_contact", ["no contact after 0.75 s"]),
    ]
    for values, what, words in cases:
        sup = Supervisor(LIM, compiled)
        reason = sup.step(**{**OK, "t": 2.5, "s": 0.3, **values})  # type: ignore[arg-type]
        assert reason is not None and reason.what == what
        assert (reason.t, reason.s) == (2.5, 0.3)
        assert (reason.x, reason.y) == (values.get("cx", OK["cx"]), values.get("cy", OK["cy"]))
        for w in words:
            assert w in reason.message, (what, reason.message)
        assert sup.reason is reason
    sup = Supervisor(LIM, compiled)
    _step(sup, t=2.0, fn=0.0)
    reason = sup.step(**{**OK, "t": 2.25, "fn": 0.0})  # type: ignore[arg-type]
    assert reason is not None and reason.what == "contact_lost"
    assert "contact lost for more than 0.0625 s (since t = 2 s)" in reason.message


def test_the_limits_are_frozen_and_default_to_no_margin_workspace_or_timeout(compiled: bool) -> None:
    bare = SupervisorLimits(40.0, 0.002, 0.25, 0.0625, LIM.joint_ranges)
    with pytest.raises(dataclasses.FrozenInstanceError):
        bare.force_max = 50.0  # type: ignore[misc]
    assert (bare.joint_margin, bare.approach_timeout_s) == ((0.0, 0.0, 0.0), math.inf)
    assert bare.workspace_x == (-math.inf, math.inf) and bare.workspace_y == (-math.inf, math.inf)
    assert (bare.horizon, bare.guard, bare.dt) == (0.01, 0.85, 1e-3)
    # No margin: each joint's range itself; no workspace: anywhere; no timeout: ever.
    for values in ({"q": (0.0, 1.5, 0.5)}, {"cx": -1e9, "cy": 1e9}, {"phase": "approach", "phase_time": 1e9}):
        assert _step(Supervisor(bare, compiled), **{**values, "fn": 0.0}) is None, values
