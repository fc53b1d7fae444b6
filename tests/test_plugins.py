"""Extension in one place (polishbot.plugins): the example plugin package, installed with pip
into a folder of its own, adds a force controller and a supervisor limit that ``polishbot
simulate`` runs compiled; and a plugin that cannot be imported, is not a registration, cannot be
compiled, takes keys that fail validation, or takes a name already taken is refused in one line
naming it (exit 2)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "examples" / "plugins"
FAST = "[planning]\nfeeds_m_s = [0.2, 0.3, 0.2]\n"


def _simulate(
    tmp: Path, paths: list[Path], config: str, name: str = "run"
) -> subprocess.CompletedProcess[str]:
    cfg = tmp / f"{name}.toml"
    cfg.write_text(config)
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([*map(str, paths), os.environ.get("PYTHONPATH", "")]),
        "NUMBA_CACHE_DIR": str(tmp / "numba"),
    }
    cmd = [
        sys.executable,
        "-m",
        "polishbot.cli.main",
        "simulate",
        "--config",
        str(cfg),
        "--out",
        str(tmp / name),
    ]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=900)


@pytest.mark.slow
def test_the_example_plugins_installed_with_pip_run_compiled(tmp_path: Path) -> None:
    site = tmp_path / "site"
    pip = [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site)]
    subprocess.run([*pip, str(EXAMPLE / "polishbot-extras")], check=True, capture_output=True, timeout=600)
    config = (EXAMPLE / "leaky_pi.toml").read_text() + FAST
    done = _simulate(tmp_path, [site], config)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "interpreted" not in done.stderr and "Traceback" not in done.stderr
    resolved = (tmp_path / "run" / "scenario.toml").read_text()
    assert 'controller = "leaky-pi"' in resolved and 'kernels = "compiled"' in resolved
    assert "[control.leaky_pi]" in resolved and "[supervisor.force_rate]" in resolved
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["force_error_rms_N"] < 1.0
    # Compiled: numba cached the plugin's kernels (their first-class functions) with polishbot's.
    cached = {p.name.split("-")[0] for p in (tmp_path / "numba").rglob("*.nbi")}
    assert {"leaky_pi.update", "leaky_pi.reset", "force_rate.check"} <= cached, sorted(cached)
    # The plugin limit, set low, stops the job with its own sentence (exit 3, the folder written).
    low = config.replace("max_rate_N_s = 5000.0", "max_rate_N_s = 150.0").replace(
        "samples = 5", "samples = 2"
    )
    stopped = _simulate(tmp_path, [site], low, "low")
    assert stopped.returncode == 3, stopped.stderr[-3000:]
    assert "polishbot: aborted: the contact force rose at" in stopped.stderr
    assert json.loads((tmp_path / "low" / "summary.json").read_text())["abort_reason"]["what"] == "force-rate"


def _installed(site: Path, name: str, group: str, entries: dict[str, str], module: str) -> None:
    """A distribution ``name`` in ``site`` (as pip would leave it): its module and entry points."""
    site.mkdir(exist_ok=True)
    (site / f"{name}.py").write_text(module)
    info = site / f"{name}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    lines = "\n".join(f"{k} = {v}" for k, v in entries.items())
    (info / "entry_points.txt").write_text(f"[{group}]\n{lines}\n")


UNCOMPILABLE = """
import numpy as np
from polishbot import plugins
from polishbot.kernels import kernel
from polishbot.layout import Field, layout, new
P = layout("p", Field("k", "", ""))
S = layout("s", Field("u", "", ""), Field("mode", "", "", "i8"), Field("faults", "", "", "i8"))
class Keys(plugins.FrozenModel):
    k: float = 1.0
@kernel
def reset(p, s):
    s[:] = 0.0
def helper(x):
    return x


@kernel
def update(p, s, e):
    return helper(e)  # a plain Python function: numba cannot compile the call
BROKEN = plugins.Controller("broken", P, S, Keys, lambda c, dt, u: new(P, k=c.k), reset, update, ("one",))
"""

DUPLICATE = UNCOMPILABLE.replace('"broken"', '"pid"').replace("BROKEN", "MINE")


@pytest.mark.parametrize(
    ("name", "entries", "module", "words"),
    [
        (
            "no_such",
            {"gone": "no_such_module_at_all:X"},
            "",
            ["'gone'", "cannot be imported", "ModuleNotFoundError"],
        ),
        (
            "not_one",
            {"thing": "not_one:THING"},
            "THING = 42\n",
            ["'thing'", "is not a polishbot.plugins.Controller"],
        ),
        (
            "broken_pkg",
            {"broken": "broken_pkg:BROKEN"},
            UNCOMPILABLE,
            ["'broken'", "cannot be compiled", "update"],
        ),
        ("twice", {"mine": "twice:MINE"}, DUPLICATE, ["'pid' is registered twice", "by polishbot", "'mine'"]),
    ],
    ids=["import", "not a registration", "compile", "duplicate"],
)
def test_a_bad_plugin_is_refused_in_one_line_naming_it(
    tmp_path: Path, name: str, entries: dict[str, str], module: str, words: list[str]
) -> None:
    site = tmp_path / "site"
    _installed(site, name, "polishbot.controllers", entries, module)
    done = _simulate(tmp_path, [site], FAST)
    err = [ln for ln in done.stderr.splitlines() if ln.strip()]
    assert done.returncode == 2, done.stderr[-3000:]
    assert "Traceback" not in done.stderr
    line = [ln for ln in err if ln.startswith("polishbot: error:")]
    assert len(line) == 1, err
    for w in words:
        assert w in line[0], line[0]
    assert "group 'polishbot.controllers'" in line[0]
    assert not (tmp_path / "run").exists()


def test_a_plugins_keys_that_fail_validation_name_the_dotted_key(tmp_path: Path) -> None:
    site = tmp_path / "site"
    module = (EXAMPLE / "polishbot-extras" / "src" / "polishbot_extras" / "leaky_pi.py").read_text()
    _installed(site, "leaky", "polishbot.controllers", {"leaky-pi": "leaky:CONTROLLER"}, module)
    done = _simulate(
        tmp_path, [site], FAST + '[control]\ncontroller = "leaky-pi"\n[control.leaky_pi]\nkp = -1.0\n'
    )
    assert done.returncode == 2, done.stderr[-3000:]
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("polishbot: error:") and "control.leaky_pi.kp" in last and "-1.0" in last
    assert not (tmp_path / "run").exists()


def test_the_extending_doc_shows_the_example_plugins_whole() -> None:
    """docs/extending.md shows the example's modules as they are (the controller as a diff)."""
    doc = (REPO / "docs" / "extending.md").read_text()
    pkg = EXAMPLE / "polishbot-extras" / "src" / "polishbot_extras"
    diff = "\n".join("+" + line for line in (pkg / "leaky_pi.py").read_text().rstrip("\n").split("\n"))
    assert diff in doc
    assert (pkg / "force_rate.py").read_text().rstrip() in doc
    assert (EXAMPLE / "leaky_pi.toml").read_text().rstrip() in doc
    for line in (EXAMPLE / "polishbot-extras" / "pyproject.toml").read_text().splitlines():
        if line.startswith(("leaky-pi =", "force-rate =")):
            assert line in doc
