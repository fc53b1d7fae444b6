"""`polishbot sweep` on Dask: a real scheduler and two workers on 127.0.0.1 give the local
default's results bit for bit, a worker killed mid-sweep loses nothing, an interrupted sweep
resumes without rerunning what it has; the statistics against their formulas; bad sweep files.
"""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from polishbot.cli.main import main

pytest.importorskip("distributed")
pq = pytest.importorskip("pyarrow.parquet")

#: A short job on a wall with the default deviations (so that both seeds matter).
SCENARIO = """seed = 0
[planning]
feeds_m_s = [0.2, 0.3, 0.2]
[deviations]
waviness_amplitude = 0.0005
bumps = 4
bump_height = 0.0003
"""


def _sweep(folder: Path, seeds: int = 3, controllers: tuple[str, ...] = ("pid", "hsic")) -> Path:
    (folder / "job.toml").write_text(SCENARIO, encoding="utf-8")
    file = folder / "sweep.toml"
    ctrl = ", ".join(f'"{c}"' for c in controllers)
    file.write_text(
        f'scenario = "job.toml"\nseeds = {seeds}\nseed_keys = ["seed", "deviations.seed"]\n'
        f'[axes]\n"control.controller" = [{ctrl}]\n',
        encoding="utf-8",
    )
    return file


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _rows(out: Path) -> list[dict[str, object]]:
    rows: list[dict[str, object]] = pq.read_table(out / "results.parquet").to_pylist()
    return rows


@pytest.fixture(scope="module")
def cluster() -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """A Dask scheduler and two single-threaded workers, each its own process, on 127.0.0.1."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": env}
    sched = subprocess.Popen(
        ["dask", "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"], **quiet
    )
    workers = [
        subprocess.Popen(
            ["dask", "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard", "--name", f"w{i}"],
            **quiet,
        )
        for i in range(2)
    ]
    from distributed import Client

    deadline = time.time() + 60
    while True:
        try:
            with Client(address, timeout="2s") as c:
                if len(c.scheduler_info()["workers"]) == 2:
                    break
        except OSError:
            pass
        assert time.time() < deadline, "the cluster did not come up"
        time.sleep(0.5)
    yield address, workers
    for p in [*workers, sched]:
        p.kill()
        p.wait(timeout=30)


def test_a_sweep_on_a_real_cluster_equals_the_local_default_bit_for_bit(
    tmp_path: Path, cluster: tuple[str, list[subprocess.Popen[bytes]]], capsys: pytest.CaptureFixture[str]
) -> None:
    file = _sweep(tmp_path, seeds=2)
    local, remote = tmp_path / "local", tmp_path / "remote"
    assert main(["sweep", str(file), "--out", str(local), "--workers", "2"]) == 0
    assert main(["sweep", str(file), "--out", str(remote), "--scheduler", cluster[0]]) == 0
    capsys.readouterr()
    a, b = _rows(local), _rows(remote)
    assert len(a) == 4 and a == b  # every column, every run, bit for bit
    assert {r["control.controller"] for r in a} == {"pid", "hsic"} and {r["seed"] for r in a} == {0, 1}
    assert all(r["error"] is None and r["status"] == "completed" for r in a)
    # The seeds matter (other sensor noise, another part): the runs of one cell differ.
    pid = [r["force_error_rms_N"] for r in a if r["control.controller"] == "pid"]
    assert pid[0] != pid[1]
    stats = (local / "stats.csv").read_text(encoding="utf-8").splitlines()
    assert len(stats) == 3 and stats[0].startswith("control.controller,")
    assert (local / "force_error_rms_N.png").read_bytes().startswith(b"\x89PNG")


def test_killing_a_worker_mid_sweep_loses_no_result(
    tmp_path: Path, cluster: tuple[str, list[subprocess.Popen[bytes]]]
) -> None:
    address, workers = cluster
    file = _sweep(tmp_path, seeds=3)
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "polishbot.cli.main",
            "sweep",
            str(file),
            "--out",
            str(out),
            "--scheduler",
            address,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    deadline = time.time() + 120
    while not (out / "runs").is_dir() or not any((out / "runs").glob("*.json")):
        assert proc.poll() is None and time.time() < deadline, "the sweep did not start"
        time.sleep(0.2)
    workers[0].send_signal(signal.SIGKILL)  # a worker dies with a run in hand
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err.decode()
    rows = _rows(out)
    assert len(rows) == 6 and all(r["error"] is None for r in rows)
    assert len(list((out / "runs").glob("*.json"))) == 6


def test_an_interrupted_sweep_resumes_without_rerunning_finished_runs(tmp_path: Path) -> None:
    file = _sweep(tmp_path, seeds=3)
    out = tmp_path / "out"
    cmd = [
        sys.executable,
        "-m",
        "polishbot.cli.main",
        "sweep",
        str(file),
        "--out",
        str(out),
        "--workers",
        "1",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 180
    while not (out / "runs").is_dir() or len(list((out / "runs").glob("*.json"))) < 2:
        assert proc.poll() is None and time.time() < deadline, "the sweep ended or stalled"
        time.sleep(0.02)  # the kill must come before the last of the six runs, each a fraction of a second
    os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its cluster, at once
    proc.wait(timeout=30)
    before = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}
    assert 2 <= len(before) < 6 and not (out / "results.parquet").exists()
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=True)
    assert f"{6 - len(before)} runs now, {len(before)} already there" in again.stderr
    after = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}
    assert len(after) == 6 and all(after[k] == v for k, v in before.items())  # not rerun
    assert len(_rows(out)) == 6


def test_cell_statistics_against_the_t_interval_and_the_paired_test() -> None:
    from scipy import stats as sst

    from polishbot.sweep.stats import cell_stats, paired, summarize

    x = [1.0, 2.0, 4.0, 7.0]
    s = summarize(x)
    mean, sd = 3.5, math.sqrt(((1 - 3.5) ** 2 + (2 - 3.5) ** 2 + (4 - 3.5) ** 2 + (7 - 3.5) ** 2) / 3)
    half = 3.182446305284263 * sd / 2.0  # t(0.975, 3) · s / √4
    assert (s.n, s.mean, s.std) == (4, pytest.approx(mean), pytest.approx(sd))
    assert (s.ci_low, s.ci_high) == (pytest.approx(mean - half), pytest.approx(mean + half))
    assert summarize([2.5]).ci_low == 2.5 and summarize([]).n == 0
    rows = [{"c": "a", "seed": i, "m": float(i)} for i in range(5)] + [{"c": "b", "seed": 0, "m": 9.0}]
    per = dict(cell_stats(rows, ["c"]))
    assert per[("a",)]["m"].mean == 2.0 and per[("b",)]["m"].n == 1 and "seed" not in per[("a",)]
    rng = np.random.default_rng(1)
    base = rng.normal(1.0, 0.3, 40)
    a = {i: float(v) for i, v in enumerate(base)}
    b = {i: float(v + 0.1 + rng.normal(0, 0.02)) for i, v in enumerate(base)}
    p = paired(a, b)
    assert p.n == 40 and p.mean_diff == pytest.approx(np.mean(base) - np.mean(list(b.values())))
    assert p.ci_high < 0 and p.significant and p.a_lower == 40
    assert p.p_t == pytest.approx(sst.ttest_rel(list(a.values()), list(b.values())).pvalue)


@pytest.mark.parametrize(
    ("body", "words"),
    [
        ('scenario = "default"\nseeds = 2\ncolour = "red"\n', "colour"),
        (
            'scenario = "default"\nseeds = 2\n[axes]\n"control.controller" = ["pid", 3]\n',
            "control.controller",
        ),
        ('scenario = "default"\nseeds = 2\n[axes]\n"control.desired_force_N" = ["twenty"]\n', "[0]"),
        ('scenario = "default"\nseeds = 2\n[axes]\n"control.controller" = []\n', "non-empty"),
        ('scenario = "default"\n[axes]\n"control.controller" = ["pid"]\n', "seeds"),
        ('scenario = "default"\nseeds = []\n', "seeds"),
        ('scenario = "default"\nseeds = 0\n', "seeds"),
        ('scenario = "default"\nseeds = [1, 1]\n', "repeat"),
        (
            'scenario = "default"\nseeds = 2\n[axes]\n"control.controller" = ["pid"]\n'
            '[axes.control]\ncontroller = ["hsic"]\n',
            "twice",
        ),
        ('scenario = "default"\nseeds = 2\n[axes]\n"control.colour" = [1]\n', "not a key"),
        ('scenario = "nowhere.toml"\nseeds = 2\n', "neither"),
        ('scenario = "default"\nseeds = 2\nseed_keys = ["planning.planner"]\n', "seed_keys"),
        ('scenario = "default"\nseeds = 2\n[axes]\nseed = [1, 2]\n', "seed"),
    ],
)
def test_a_bad_sweep_file_is_one_line_exit_2_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], body: str, words: str
) -> None:
    file = tmp_path / "bad.toml"
    file.write_text(body, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["sweep", str(file), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "bad.toml" in err and words in err, err
    assert not out.exists()


def test_an_unreachable_scheduler_or_another_sweeps_folder_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    file = _sweep(tmp_path, seeds=1, controllers=("pid",))
    out = tmp_path / "out"
    t0 = time.perf_counter()
    code = main(["sweep", str(file), "--out", str(out), "--scheduler", f"tcp://127.0.0.1:{_free_port()}"])
    assert code == 2 and time.perf_counter() - t0 < 60
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "--scheduler" in err and "cannot be reached" in err
    # A folder holding another sweep's results: refused, and left as it was.
    other = tmp_path / "other"
    other.mkdir()
    (other / "sweep.toml").write_text('scenario = "default"\nseeds = [5]\n', encoding="utf-8")
    (other / "results.parquet").write_bytes(b"theirs")
    assert main(["sweep", str(file), "--out", str(other)]) == 2
    assert "another sweep" in capsys.readouterr().err
    assert (other / "results.parquet").read_bytes() == b"theirs"
    json.dumps(err)


def test_a_run_that_fails_records_its_error_and_the_sweep_goes_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A shell too wide for the arm is valid input but cannot be polished: each of its runs
    records the error in its row, the sweep ends normally and its statistics count no value."""
    file = tmp_path / "wide.toml"
    file.write_text('scenario = "default"\nseeds = 2\n[axes]\n"shell.radius_m" = [0.9]\n', encoding="utf-8")
    out = tmp_path / "out"
    assert main(["sweep", str(file), "--out", str(out), "--workers", "1"]) == 0
    assert "2 failed" in capsys.readouterr().err
    rows = _rows(out)
    assert len(rows) == 2 and all(r["status"] == "error" and "unreachable" in str(r["error"]) for r in rows)
