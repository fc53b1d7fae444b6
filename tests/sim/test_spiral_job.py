"""The spiral in closed loop on a small shell: the deputy body turning the shell in the loop,
its load against μ·F_n·ρ, the depth against Preston's k_p·F_d/p, the force held, the plan's
predicted removal even, and the scenario's rules for the spiral and its target."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot.errors import ParameterError
from polishbot.planning import shell_inner_wall_path
from polishbot.sim.coverage import TargetMap, run_coverage
from polishbot.sim.coverage.removal import RemovalGrid, footprint_segments, swept_depth
from polishbot.sim.coverage.spiral import plan_coverage_spiral
from polishbot.sim.job.scenario import Scenario, embedded_scenario_text

FULL = Scenario.from_toml_text(embedded_scenario_text("full-coverage"))


def small(**coverage: object) -> Scenario:
    """The full-coverage scenario on a shell of radius 0.12 m with a 50 mm cylinder."""
    cov = FULL.coverage.replace(**coverage) if coverage else FULL.coverage
    shell = FULL.shell.replace(radius_m=0.12, cylinder_length_m=0.05, x0_m=0.6)
    return FULL.model_copy(update={"coverage": cov, "shell": shell})


@pytest.fixture(scope="module")
def spiral():  # type: ignore[no-untyped-def]
    # A coarse pitch (the track's half width) and a slow surface speed: a short job (about 70 s).
    sc = small(target=None, target_depth_um=None, pitch_m=0.03, surface_speed_m_s=0.1)
    return run_coverage(sc)


def test_the_spiral_completes_with_the_force_held_and_the_deputy_in_its_limits(spiral) -> None:  # type: ignore[no-untyped-def]
    """No contact lost, force error RMS within 0.5 N, the deputy body's torque within its
    limit and its tracking error within 1 mrad."""
    m = spiral.metrics
    assert m["status"] == "completed", m["abort_reason"]
    assert m["contact_fraction"] == 1.0 and m["faults"]["contact_lost"] == 0
    assert m["force_error_rms_N"] < 0.5
    assert 0.0 < m["deputy_torque_peak_N_m"] <= spiral.scenario.deputy.torque_max_N_m
    assert m["deputy_tracking_error_max_rad"] < 1e-3


def test_the_tools_friction_loads_the_deputy_body_with_mu_fn_rho(spiral) -> None:  # type: ignore[no-untyped-def]
    """On the cylinder, turning steadily (the shell's sliding ρφ̇ = 0.1 m/s ≫ the feed), the
    load on the shell is −μ·F_n·ρ to 1 % (ρ = 0.12 m: the contact's distance from the axis)."""
    job = spiral.passes[0]
    log, sc = job.log, job.scenario
    dep = log.deputy
    pol = log.polishing & (np.abs(np.abs(log.touch[:, 1]) - 0.12) < 1e-3) & (dep[:, 2] > 0.5)
    assert pol.sum() > 1000
    expected = -sc.contact.friction * log.normal_force[pol] * np.abs(log.touch[pol, 1])
    np.testing.assert_allclose(dep[pol, 4], expected, rtol=1e-2)


def test_the_depth_is_prestons_k_p_f_over_p(spiral) -> None:  # type: ignore[no-untyped-def]
    """The mean depth outside the pole caps is k_p·F_d/p within 3 % (the turns p apart each
    remove k_p·3F/(4a)·(1 − w²/a²), whose mean over p is k_p·F/p)."""
    sc = spiral.scenario
    expected = sc.tool.preston_m2_N * sc.control.desired_force_N / sc.coverage.pitch_m
    assert spiral.metrics["removal_depth_mean_um"] == pytest.approx(expected * 1e6, rel=0.03)


def _ripple(pitch: float, a: float) -> float:
    """Return min/max over w of Σ_k (1 − ((w − k·p)/a)²)₊, the evenness of straight tracks p apart."""
    w = np.linspace(0.0, pitch, 201)[:, None]
    k = np.arange(-10, 11)[None, :]
    total = np.clip(1.0 - ((w - k * pitch) / a) ** 2, 0.0, None).sum(axis=1)
    return float(total.min() / total.max())


def test_the_planned_helix_at_a_third_of_the_half_width_removes_evenly() -> None:
    """The plan alone, its footprint swept at a constant force: at p = a/3 the removal outside
    the pole caps is as even (min/max) as straight tracks p apart (0.959), within 0.02 (the helix
    on the heads' curved surface, developed flat around each cell)."""
    sc = small(target=None, target_depth_um=None, pitch_m=0.01)
    path = shell_inner_wall_path(0.12, 0.05, None, sc.shell.x0_m)
    assert _ripple(0.01, 0.03) == pytest.approx(0.959, abs=1e-3)
    plan = plan_coverage_spiral(sc, path, 0.01)
    rho = np.abs(path.point(plan.s)[:, 1])
    work = np.concatenate([20.0 * np.hypot(np.diff(plan.s), rho[1:] * np.diff(plan.phi)), [0.0]])
    grid = RemovalGrid.regular(path.length, lambda s: np.abs(path.point(s)[:, 1]), 0.005, math.radians(1.0))
    depth = swept_depth(grid, *footprint_segments(plan.s, plan.phi, work, 0.0025, rho), 0.03, 1e-10)
    body = depth[grid.rho >= 0.03]
    assert body.min() / body.max() >= _ripple(0.01, 0.03) - 0.02


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"target": "uniform", "target_depth_um": None}, "is needed by target"),
        ({"target": None, "target_depth_um": 0.2}, "needs target"),
        ({"target": None, "target_depth_um": None, "pitch_m": None}, "or a target is needed by the spiral"),
        ({"pitch_m": 0.01}, "not both"),
        ({"target": None, "target_depth_um": None, "pitch_m": 0.2}, "bare bands"),
        ({"strategy": "meridians", "target": None, "target_depth_um": None, "pitch_m": 0.01}, "spiral"),
    ],
)
def test_the_scenario_refuses_a_spiral_it_cannot_plan(changes: dict, words: str) -> None:  # type: ignore[type-arg]
    data = FULL.model_dump()
    data["coverage"].update(changes)
    with pytest.raises(Exception, match=words):
        Scenario.model_validate(data)


def test_a_target_too_shallow_for_the_spiral_is_refused_before_the_work() -> None:
    """A depth below what one turn per track width removes (k_p·F_d/w) names the key and the
    least depth, before any simulation."""
    with pytest.raises(ParameterError, match="shallower") as err:
        run_coverage(small(target_depth_um=0.01))
    assert err.value.field == "coverage.target_depth_um"
    with pytest.raises(ParameterError, match="shallower"):
        run_coverage(small(target="map.csv", target_depth_um=None), target=TargetMap.uniform(1e-9))


def test_simulate_polishes_a_target_map_within_5_percent(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    """`polishbot simulate` with a CSV target varying ±25 % in s and φ: the dwell plan's spiral in
    closed loop removes it within 5 % RMS of the mean target outside the pole caps (the helix's
    ripple at p = a/2 included), the force error RMS within 0.5 N, and the run folder holds the
    maps and the deputy body's figure. About 40 s."""
    import json

    from polishbot.cli.main import main
    from polishbot.io import write_target_map

    path = shell_inner_wall_path(0.12, 0.05, None, 0.6)
    s = np.linspace(0.0, path.length, 31)
    phi = np.radians(np.arange(0.0, 360.0, 15.0))
    depth = 0.1333e-6 * (
        1 + 0.125 * np.cos(4 * np.pi * s / path.length)[:, None] + 0.125 * np.sin(phi)[None, :]
    )
    write_target_map(TargetMap(s, phi, depth), tmp_path / "map.csv")
    cfg = tmp_path / "job.toml"
    cfg.write_text(
        "[shell]\nradius_m = 0.12\ncylinder_length_m = 0.05\nx0_m = 0.6\n"
        '[coverage]\nstrategy = "spiral"\ntarget = "map.csv"\n'
        "footprint_width_m = 0.06\nsurface_speed_m_s = 0.12\n"
    )
    out = tmp_path / "run"
    assert main(["simulate", "--config", str(cfg), "--out", str(out), "--json"]) == 0
    m = json.loads(capsys.readouterr().out)
    assert m["status"] == "completed"
    assert m["removal_error_rms_pct"] <= 5.0
    assert m["force_error_rms_N"] <= 0.5 and m["faults"]["contact_lost"] == 0
    assert 0.5 * 20.0 <= m["dwell_force_N"][0] <= m["dwell_force_N"][1] <= 1.5 * 20.0
    for key in ("removal_uniformity", "removal_depth_mean_um", "removal_error_max_pct", "dwell_unreached"):
        assert key in m
    for name in ("removal_map.png", "deputy_spiral.png", "run.mcap", "report.html"):
        assert (out / name).exists()
    # The resolved scenario names the map by its absolute path, so that it reloads anywhere.
    assert f'target = "{(tmp_path / "map.csv").resolve()}"' in (out / "scenario.toml").read_text()


def test_a_target_too_deep_for_the_sample_budget_is_refused_naming_its_key() -> None:
    """A uniform depth whose pitch would make the spiral millions of samples long is refused
    before the spiral is planned, naming target_depth_um."""
    with pytest.raises(ParameterError, match="samples") as err:
        run_coverage(small(target_depth_um=5000.0))
    assert err.value.field == "coverage.target_depth_um"


def test_the_mcap_log_turns_the_deputy_joint_as_the_loop_did(spiral) -> None:  # type: ignore[no-untyped-def]
    """In run.mcap the deputy joint's position, rate and effort are the loop's φ, φ̇ and motor
    torque at each /joint_states stamp (read back by mcap-ros2-support)."""
    import io

    reader = pytest.importorskip("mcap_ros2.reader")
    from polishbot.report.run_mcap import write_run_mcap

    buf = io.BytesIO()
    write_run_mcap(buf, spiral)
    log = spiral.passes[0].log
    rows = []
    for m in reader.read_ros2_messages(io.BytesIO(buf.getvalue()), topics=["/joint_states"]):
        msg = m.ros_msg
        if "deputy" in msg.name and len(msg.name) == 5:
            i = msg.name.index("deputy")
            t = float(msg.header.stamp.sec) + 1e-9 * float(msg.header.stamp.nanosec)
            rows.append((t, msg.position[i], msg.velocity[i], msg.effort[i]))
    got = np.array(rows)
    k = np.clip(np.round(got[:, 0] / 1e-3).astype(int), 0, len(log.t) - 1)
    np.testing.assert_allclose(got[:, 1], log.deputy[k, 0], atol=1e-9)
    np.testing.assert_allclose(got[:, 2], log.deputy[k, 2], atol=1e-9)
    np.testing.assert_allclose(got[:, 3], log.deputy[k, 3], atol=1e-9)
    assert got[-1, 1] > 2.0 * math.pi  # the shell turned


def test_the_runout_moves_the_wall_the_tool_follows(spiral) -> None:  # type: ignore[no-untyped-def]
    """The shell's runout on the turning deputy body moves the wall by e·cos(φ + φ_e) along y:
    logged as such, and the tool follows it: on the cylinder the tool centre's height over the
    wall's own profile rises and falls with the shift, slope 1 within 2 % (a tool that
    stood still would press the runout into the pad, k·e = 25 N)."""
    job = spiral.passes[0]
    log, cov = job.log, job.scenario.coverage
    dep = log.deputy
    np.testing.assert_allclose(dep[:, 6], cov.runout_m * np.cos(dep[:, 0] + cov.runout_phase_rad), atol=1e-15)
    pol = log.polishing
    centre = log.tool_centre[pol]
    _, own, _ = job.real_wall.closest(centre - np.column_stack([np.zeros(pol.sum()), dep[pol, 6]]))
    cyl = np.abs(np.abs(own[:, 1]) - 0.12) < 2e-3  # the cylinder, where n̂ is along y
    assert cyl.sum() > 1000
    slope, _ = np.polyfit(dep[pol, 6][cyl], (centre[:, 1] - own[:, 1])[cyl], 1)
    assert slope == pytest.approx(1.0, abs=0.02)


def test_on_an_eccentric_shell_the_map_follows_the_material_not_the_rotation() -> None:
    """A shell 0.5 mm off the rotation's axis: its contact points slide at φ̇·(ρ + e·cos φ); mapped
    at the shell's own angle (``material_angle``) the removal around each parallel is as even as
    on a centred shell (the column means within 0.2 %), mapped at the deputy body's angle it is
    not (0.5 % and more)."""
    from polishbot.sim.coverage.result import material_angle
    from polishbot.sim.coverage.spiral import _rho_of

    path = shell_inner_wall_path(0.12, 0.05, None, 0.6)
    rho = _rho_of(path)
    sc = small(target=None, target_depth_um=None, pitch_m=0.01, surface_speed_m_s=0.1)
    plan = plan_coverage_spiral(sc, path, 0.01)
    r = np.array([rho(x) for x in plan.s])
    grid = RemovalGrid.regular(path.length, lambda s: np.array([rho(x) for x in s]), 0.005, math.radians(1.0))
    keep = grid.rho >= 0.03
    e = 5e-4
    y = r + e * np.cos(plan.phi)  # the wall above the axis, moved by the runout
    work = 20.0 * np.hypot(plan.rate * y, plan.feed) * 1e-3

    def spread(angle: np.ndarray) -> float:
        depth = swept_depth(grid, *footprint_segments(plan.s, angle, work, 0.0025, r), 0.03, 1e-10)
        col = depth[keep].mean(axis=0)
        return float(np.max(np.abs(col / col.mean() - 1.0)))

    assert spread(material_angle(plan.phi, y, e, 0.0)) < 2e-3
    assert spread(plan.phi) > 5e-3
    np.testing.assert_array_equal(material_angle(plan.phi, y, 0.0, 0.0), plan.phi)
