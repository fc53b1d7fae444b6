"""The thin shell in the job: the wall under the tool is the shell's, read back through the time
series' ``wall_compliance_m_N`` against Reissner; the cache; bad ``[shell]`` values refused."""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from polishbot.cli.main import main
from polishbot.shell import ShellSolution, solve_shell
from polishbot.shell.model import MODE_SHARE
from polishbot.sim.job.job import run_job
from polishbot.sim.job.scenario import Scenario
from polishbot.sim.job.wall import shell_spec

#: A vessel with hemispherical heads (head depth = radius) and a short cylinder, on the ideal cell.
VESSEL = """
[shell]
radius_m = 0.313
head_depth_m = 0.313
cylinder_length_m = 0.2
thickness_m = {t}
material = "aluminium"
"""


def scenario(text: str) -> Scenario:
    return Scenario.model_validate(tomllib.loads(text))


def reissner(R: float, t: float, E: float, nu: float) -> float:
    return math.sqrt(3.0 * (1.0 - nu**2)) / 4.0 * R / (E * t**2)


@pytest.mark.slow
def test_the_wall_under_the_tool_near_the_pole_is_reissners_and_t_doubled_quarters_it() -> None:
    # Through the job's log (the time series' wall_compliance_m_N): where the tool touches within
    # 30 mm of the near pole. Reissner's cap on the mid-surface radius R + t/2, within 15 %
    # (the bound; measured about 1 %).
    got = {}
    for t in (0.002, 0.004):
        res = run_job(scenario(VESSEL.format(t=t)))
        assert res.status == "completed"
        log = res.log
        touching = log.polishing & (log.normal_force > 1.0)
        near = touching & (np.hypot(*(log.tool_centre - [0.5, 0.0]).T) < 0.313 - 0.0125 + 0.03)
        assert near.sum() > 50
        c = float(np.median(log.wall_compliance[near]))
        assert c == pytest.approx(reissner(0.313 + t / 2, t, 69e9, 0.33), rel=0.15)
        got[t] = c
        assert res.metrics["shell_modes_hz"] == pytest.approx(list(res.shell.frequencies[:6]))
        assert np.all(log.wall_mode_hz[touching] > 0)
    assert got[0.002] / got[0.004] == pytest.approx(4.0, rel=0.1)


def test_a_solved_shell_is_read_from_the_cache_and_a_changed_one_is_not(tmp_path: Path) -> None:
    spec = shell_spec(scenario(VESSEL.format(t=0.003)))
    assert spec is not None
    first = solve_shell(spec)
    again = solve_shell(spec)
    assert not first.from_cache and again.from_cache
    np.testing.assert_array_equal(first.compliance, again.compliance)
    other = shell_spec(scenario(VESSEL.format(t=0.0031)))
    assert other is not None and other.key() != spec.key()


def _wall(cut: float) -> tuple[ShellSolution, tuple[np.ndarray, ...]]:
    spec = shell_spec(scenario(VESSEL.format(t=0.003)))
    assert spec is not None
    sol = solve_shell(spec)
    return sol, sol.wall_at(sol.s, 0.02, cut, 2)


def test_the_walls_oscillators_are_the_modes_that_matter_with_their_own_modal_mass() -> None:
    """At each station: the slots are the modes below the cut giving the largest shares
    φ²/ω² of the static compliance (at least MODE_SHARE), largest first, each at its own
    frequency with a·ω² = φ² (its driving-point modal mass 1/φ²); the compliances sum to the
    static compliance the FE's static solve gave (not the modes'), exactly."""
    sol, _ = _wall(1e9)
    cut = float(np.median(sol.frequencies[sol.dominant()])) + 1.0  # some places' modes above it
    a, w, zeta, f = sol.wall_at(sol.s, 0.02, cut, 2)
    np.testing.assert_allclose(a.sum(axis=1), sol.compliance, rtol=1e-12)
    omega = 2 * math.pi * sol.frequencies
    share = sol.shapes**2 / omega[:, None] ** 2
    two = 0
    for i in range(sol.s.size):
        matters = share[:, i] >= MODE_SHARE * sol.compliance[i]
        kept = [
            j for j in np.argsort(-share[:, i], kind="stable") if sol.frequencies[j] <= cut and matters[j]
        ][:2]
        for slot in range(2):
            if slot < len(kept):
                j = kept[slot]
                assert w[i, slot] == pytest.approx(omega[j], rel=1e-12)
                assert a[i, slot] * w[i, slot] ** 2 == pytest.approx(sol.shapes[j, i] ** 2, rel=1e-9)
                assert zeta[i, slot] == 0.02
            else:
                assert a[i, slot] == 0.0
        two += len(kept) == 2
        assert a[i, 2] >= 0.0 and w[i, 2] == pytest.approx(2 * math.pi * cut) and zeta[i, 2] == 0.7
    assert two > 0  # somewhere two modes matter
    assert (a[:, 0] == 0.0).any() and (a[:, 0] > 0.0).any()  # and somewhere none below the cut does
    np.testing.assert_allclose(f, sol.frequencies[sol.dominant()], rtol=1e-12)  # the shell's, reported


def test_a_mode_fades_in_between_stations_and_the_static_compliance_stays_exact() -> None:
    sol, _ = _wall(1e9)
    mid = 0.5 * (sol.s[:-1] + sol.s[1:])
    a, _, _, _ = sol.wall_at(mid, 0.02, 500.0, 2)
    want = np.exp(0.5 * (np.log(sol.compliance[:-1]) + np.log(sol.compliance[1:])))
    np.testing.assert_allclose(a.sum(axis=1), want, rtol=1e-12)
    assert (a >= 0.0).all()


def test_without_a_thickness_the_wall_is_the_one_wall_mode() -> None:
    res_spec = shell_spec(scenario("[shell]\nradius_m = 0.313\n"))
    assert res_spec is None


BAD = [
    ("thickness_m = 0.0", "shell.thickness_m"),
    ("thickness_m = -0.003", "shell.thickness_m"),
    ("thickness_m = 0.05", "no longer a thin shell"),
    ("thickness_m = [0.003, 0.003]", "one per section"),
    ("thickness_m = 0.003\nyoungs_modulus_Pa = 0.0", "shell.youngs_modulus_Pa"),
    ("thickness_m = 0.003\npoisson_ratio = 0.5", "shell.poisson_ratio"),
    ("thickness_m = 0.003\npoisson_ratio = -1.0", "shell.poisson_ratio"),
    ("thickness_m = 0.003\ndensity_kg_m3 = 0.0", "shell.density_kg_m3"),
    ("thickness_m = 0.003\nmaterial = 'unobtanium'", "shell.material"),
    ("thickness_m = 0.003\nclamps = [{at_x_m = 5.0}]", "shell.clamps"),
    ("thickness_m = 0.003\nclamps = [{at_x_m = 0.7, kind = 'glued'}]", "shell.clamps"),
    ("thickness_m = 0.003\nclamps = [{at_x_m = 0.7, kind = 'diaphragm'}]", "free to slide along its axis"),
]


def _refused(tmp_path: Path, capsys: pytest.CaptureFixture[str], toml: str, code: int) -> str:
    """Run ``polishbot simulate`` on ``toml`` in ``tmp_path``; assert it exits ``code`` with one
    error line, no traceback and nothing written; return the line."""
    cfg = tmp_path / "job.toml"
    cfg.write_text(toml)
    out = tmp_path / "run"
    got = main(["simulate", "--config", str(cfg), "--out", str(out)])
    err = capsys.readouterr().err
    errors = [ln for ln in err.splitlines() if ln.startswith("polishbot: error:")]
    assert got == code, err
    assert "Traceback" not in err and len(errors) == 1, err
    assert not out.exists() and list(tmp_path.iterdir()) == [cfg]
    return errors[0]


@pytest.mark.parametrize(("line", "needle"), BAD, ids=[b[0] for b in BAD])
def test_a_bad_shell_value_exits_2_with_one_line_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], line: str, needle: str
) -> None:
    error = _refused(tmp_path, capsys, f"[shell]\n{line}\n", 2)
    assert needle in error and str(tmp_path / "job.toml") in error, error


def test_polishbot_shell_prints_the_modes_and_writes_the_figure(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "vessel.toml"
    cfg.write_text(VESSEL.format(t=0.003))
    fig = tmp_path / "shell.png"
    assert main(["shell", str(cfg), "--out", str(fig), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    hz = [m["hz"] for m in info["modes"]]
    assert hz == sorted(hz) and len(hz) >= 6
    assert info["compliance_m_N"]["max"] > info["compliance_m_N"]["min"] > 0
    # the same numbers as the solve the job uses
    spec = shell_spec(scenario(VESSEL.format(t=0.003)))
    assert spec is not None
    assert hz[0] == pytest.approx(float(solve_shell(spec).frequencies[0]), rel=1e-12)


def test_polishbot_shell_without_a_thickness_says_what_is_missing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fig = tmp_path / "shell.png"
    assert main(["shell", "--scenario", "default", "--out", str(fig)]) == 2
    err = capsys.readouterr().err
    assert "shell.thickness_m" in err and "Traceback" not in err
    assert not fig.exists()


def test_a_shell_stiffer_than_modes_max_hz_keeps_its_lowest_modes() -> None:
    # a small vessel (R 50 mm, 0.5 mm): its lowest mode is above 2 kHz, and it is not refused
    spec = shell_spec(scenario("[shell]\nradius_m = 0.05\ncylinder_length_m = 0.1\nthickness_m = 0.0005\n"))
    assert spec is not None
    sol = solve_shell(spec)
    assert sol.frequencies.size == 6 and sol.frequencies[0] > spec.modes_max_hz
    assert np.all(np.diff(sol.frequencies) >= 0.0)


def test_the_hertz_walls_material_is_the_shells_also_on_a_copied_scenario() -> None:
    # A copy (replace, or a run's resolved scenario read again) states every key: the wall's
    # material, not given, must stay the shell's, and one given must stay the given one.
    from polishbot.sim.job.wall import contact_on_wall

    sc = scenario(VESSEL.format(t=0.003) + '[contact]\nlaw = "hertz"\n')
    for s in (sc, sc.replace(seed=1)):
        c = contact_on_wall(s)
        assert (c.wall_modulus_Pa, c.wall_poisson_ratio) == (69e9, 0.33)
    given = scenario(VESSEL.format(t=0.003) + '[contact]\nlaw = "hertz"\nwall_modulus_Pa = 1e11\n')
    assert contact_on_wall(given.replace(seed=1)).wall_modulus_Pa == 1e11
    assert contact_on_wall(scenario('[contact]\nlaw = "hertz"\n')).contact_modulus == pytest.approx(
        1 / (2 * (1 - 0.3**2) / 210e9)
    )


def test_a_shell_solves_to_the_same_bits_twice() -> None:
    # ARPACK starts from a seeded vector: left random, a mode's shape, and with it the dominant
    # mode where two give nearly the same share, changed from run to run
    spec = shell_spec(scenario(VESSEL.format(t=0.003)))
    assert spec is not None
    a, b = solve_shell(spec, use_cache=False), solve_shell(spec, use_cache=False)
    for name in ("compliance", "frequencies", "shapes"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_a_failed_eigen_solve_exits_4_naming_the_solver_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """ARPACK that does not converge is the solver's trouble, not the input's: one line naming
    the solver and the harmonic, exit 4, no run folder, nothing cached."""
    import scipy.sparse.linalg

    def fail(*_args: object, **_kwargs: object) -> None:
        raise scipy.sparse.linalg.ArpackNoConvergence(
            "no convergence (3 iterations)", np.zeros(0), np.zeros((0, 0))
        )

    monkeypatch.setattr(scipy.sparse.linalg, "eigsh", fail)
    error = _refused(tmp_path, capsys, VESSEL.format(t=0.0029), 4)  # a geometry not solved before here
    assert "ARPACK" in error and "harmonic n =" in error, error
