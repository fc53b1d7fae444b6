"""Running a sweep's jobs on Dask distributed, one task per run, and keeping every result.

By default the runs go to an embedded ``LocalCluster`` sized to the machine (one process per CPU,
one thread each: the jobs are pure Python and hold the GIL). With a scheduler's address they go to
that cluster; the workers need polishbot installed, and nothing else: a task carries its run's
resolved scenario as JSON and returns its row.

Nothing is lost:

* each finished run is written at once, atomically, as ``runs/<id>.json`` in the output folder,
  so that a sweep stopped at any point and run again with the same ``--out`` runs only what it
  lacks;
* a worker that dies mid-run is replaced by Dask, which sends its tasks to another worker
  (``distributed.scheduler.allowed-failures`` times);
* a run whose job fails records the error in its row (``error``), and the sweep goes on.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from polishbot.errors import ParameterError, PolishbotError, require
from polishbot.sweep.spec import Run, SweepSpec

__all__ = [
    "client_for", "flatten_metrics", "require_engine", "run_in_memory", "run_one", "run_sweep", "stream_runs",
]  # fmt: skip


def flatten_metrics(metrics: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Return the summary as flat columns: numbers as they are (bools as 0/1), lists as
    ``name.0``, ``name.1``…, tables (faults, the abort's reason) as ``name.key``; strings kept."""
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten_metrics(value, f"{name}."))
        elif isinstance(value, list | tuple):
            for i, v in enumerate(value):
                out[f"{name}.{i}"] = int(v) if isinstance(v, bool) else v
        elif isinstance(value, bool):
            out[name] = int(value)
        else:
            out[name] = value
    return out


def run_one(scenario_json: str) -> dict[str, Any]:
    """Run the job of one resolved scenario (JSON, its seed inside) and return its flat row.

    A job that fails returns a row with ``error`` (the exception's type and message) and
    ``status`` "error" instead of raising: one bad run does not stop the sweep. Pure: the same
    scenario gives the same row, bit for bit, on any worker. Where the worker's numba cannot
    compile the kernels, the run is run interpreted (the same results)."""
    from polishbot.kernels import CompileError
    from polishbot.sim.job.scenario import Scenario

    try:
        scenario = Scenario.from_mapping(json.loads(scenario_json))
        try:
            metrics = _metrics(scenario)
        except CompileError:
            sim = scenario.simulation.replace(kernels="interpreted")
            metrics = _metrics(scenario.model_copy(update={"simulation": sim}))
    except Exception as exc:  # the sweep's contract: a failed run is a row, never a lost sweep
        kind = "bad input" if isinstance(exc, PolishbotError) else "fault"
        return {"status": "error", "error": f"{kind}: {type(exc).__name__}: {exc}"}
    row = flatten_metrics(metrics)
    row["error"] = None
    return row


def _metrics(scenario: Any) -> dict[str, Any]:
    """Return the metrics of the job, or full coverage, of a resolved scenario."""
    from polishbot.io import load_workpiece_drawing

    loaded = load_workpiece_drawing(scenario.workpiece)  # the sweep resolved its path
    drawing = loaded.path if loaded is not None else None
    if scenario.coverage.is_full:
        from polishbot.io import load_scenario_target
        from polishbot.sim.coverage import run_coverage

        cov = scenario.coverage
        # A target map's path, like a drawing's, was resolved by the sweep.
        target = (
            load_scenario_target(scenario, cov.target, drawing)
            if cov.target is not None and cov.target_is_file
            else None
        )
        return run_coverage(scenario, jobs=1, drawing=drawing, target=target).metrics
    from polishbot.sim.job import run_job

    return run_job(scenario, drawing=drawing).metrics


def require_engine(tuning: bool = False) -> None:
    """Raise :class:`~polishbot.errors.MissingDependencyError` where Dask distributed (and, for the
    tuning, Optuna) is not installed: before any work, so that nothing is compiled or written."""
    require("the sweep engine (sweep, compare --seeds, tune-force)", "sweep", "dask", "distributed")
    if tuning:
        require("tune-force", "sweep", "optuna")


@contextmanager
def client_for(scheduler: str | None, workers: int = 0) -> Iterator[Any]:
    """Yield a Dask client: of the cluster at ``scheduler`` (``tcp://host:port``), or of an
    embedded LocalCluster of ``workers`` processes (0: one per CPU), one thread each. An
    unreachable scheduler is a :class:`ParameterError` naming it, raised within seconds; dask
    not installed, a :class:`~polishbot.errors.MissingDependencyError`."""
    require_engine()
    import dask
    from distributed import Client, LocalCluster

    dask.config.set({"distributed.worker.daemon": False, "logging.distributed": "error"})
    if scheduler:
        try:
            client = Client(scheduler, timeout="5s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ParameterError(
                "--scheduler", scheduler, f"cannot be reached ({type(exc).__name__})"
            ) from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or (os.cpu_count() or 1)
    with (
        LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",  # a free port: never a clash with another cluster
            worker_dashboard_address=":0",
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def stream_runs(client: Any, runs: Iterable[Run]) -> Iterator[tuple[Run, dict[str, Any]]]:
    """Submit every run to ``client`` and yield (run, row) as each finishes (any order)."""
    from distributed import as_completed

    by_key: dict[str, Run] = {}
    futures = []
    for run in runs:
        key = f"polishbot-run-{run.run_id}"
        by_key[key] = run
        futures.append(client.submit(run_one, run.scenario_json, key=key, pure=False, retries=2))
    for future, row in as_completed(futures, with_results=True):
        yield by_key[future.key], row
        future.release()


def run_in_memory(
    spec: SweepSpec,
    scheduler: str | None = None,
    workers: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """Run every run of ``spec`` and return the rows in the sweep's order, keeping nothing on
    disk (``polishbot compare --seeds``)."""
    done: dict[str, dict[str, Any]] = {}
    with client_for(scheduler, workers) as client:
        for run, row in stream_runs(client, spec.runs):
            done[run.run_id] = row
            if progress is not None:
                progress(len(done), len(spec.runs))
    return [_line(spec, run, done[run.run_id]) for run in spec.runs]


def _line(spec: SweepSpec, run: Run, row: dict[str, Any]) -> dict[str, Any]:
    line: dict[str, Any] = dict(zip(spec.axis_names, run.cell, strict=True))
    line.update({"seed": run.seed, "run_id": run.run_id})
    line.update(row)
    return line


def _read_done(folder: Path, wanted: dict[str, Run]) -> dict[str, dict[str, Any]]:
    done: dict[str, dict[str, Any]] = {}
    for file in folder.glob("*.json"):
        if file.stem not in wanted:
            continue
        try:
            doc = json.loads(file.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            continue  # unreadable: run it again
        done[file.stem] = doc["row"]
    return done


def run_sweep(
    spec: SweepSpec,
    out: Path,
    scheduler: str | None = None,
    workers: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[list[dict[str, Any]], int]:
    """Run the sweep's runs that ``out/runs`` does not hold yet; return every run's row (the
    axes by dotted name, ``seed``, ``run_id`` and the metrics), in the sweep's order, and how many
    ran now. ``out`` must be new, empty, or hold this same sweep (its ``sweep.toml``)."""
    from polishbot.io import write_text_atomic

    check_out(spec, out)
    runs_dir = out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "sweep.toml", spec.resolved_toml())
    wanted = {r.run_id: r for r in spec.runs}
    done = _read_done(runs_dir, wanted)
    todo = [r for r in spec.runs if r.run_id not in done]
    total = len(spec.runs)
    if progress is not None:
        progress(len(done), total)
    if todo:
        with client_for(scheduler, workers) as client:
            for run, row in stream_runs(client, todo):
                doc = {"run_id": run.run_id, "seed": run.seed, "cell": list(run.cell), "row": row}
                write_text_atomic(runs_dir / f"{run.run_id}.json", json.dumps(doc))
                done[run.run_id] = row
                if progress is not None:
                    progress(len(done), total)
    return [_line(spec, run, done[run.run_id]) for run in spec.runs], len(todo)


def check_out(spec: SweepSpec, out: Path) -> None:
    """Raise :class:`ParameterError` naming ``--out`` unless it is new, an empty folder, or the
    folder of this very sweep (the same resolved sweep.toml)."""
    from polishbot.io import check_output_location

    check_output_location(out, "--out", folder=True)
    if not out.exists():
        return
    own = out / "sweep.toml"
    if own.is_file():
        if own.read_text(encoding="utf-8") != spec.resolved_toml():
            raise ParameterError("--out", str(out), "holds another sweep's results (its sweep.toml differs)")
        return
    if any(out.iterdir()):
        raise ParameterError(
            "--out", str(out), "holds other files and no sweep.toml; choose a new or empty folder"
        )
