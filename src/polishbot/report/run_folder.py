"""The run folder of ``polishbot simulate``: everything a run produced, written atomically.

Contents: ``scenario.toml`` (the resolved scenario, with the version and the seed; reloadable),
``summary.json`` (the metrics, units in the keys), ``timeseries.csv`` and
``timeseries.parquet`` (units in the column names), ``run.mcap`` (the run as a ROS 2 log, for
Foxglove: :mod:`polishbot.report.run_mcap`) with ``metadata.yaml`` (so that the folder is a
rosbag2 bag: :mod:`polishbot.io.rosbag2`) and ``foxglove_layout.json`` (a Foxglove layout for
it), the PNG figures and ``report.html`` (self-contained,
with an animated view of the job). The folder appears only when complete: it is built beside
its place and renamed into it, so a run killed midway leaves no half-written folder.
"""

from __future__ import annotations

import json
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from polishbot import __version__, units
from polishbot.io import atomic_directory
from polishbot.io.rosbag2 import write_bag_metadata
from polishbot.io.tables import arrow_table, write_table_csv, write_table_parquet
from polishbot.layout import spec
from polishbot.report.animation import animation_data, animation_html
from polishbot.report.figures import png_bytes
from polishbot.report.html import html_report
from polishbot.report.run_mcap import foxglove_layout, write_description_mcap, write_run_mcap_file
from polishbot.sim.coverage import CoverageResult
from polishbot.sim.job import JobResult
from polishbot.sim.job.scenario import Scenario
from polishbot.sim.loop.log import DEPUTY_LOG as DL
from polishbot.sim.loop.log import LOG, export_columns
from polishbot.sim.loop.phases import PHASES, POLISH

__all__ = [
    "resolved_scenario_toml",
    "timeseries",
    "write_measured_profile",
    "write_run_folder",
    "write_scan_abort_folder",
]

CAPTIONS = {
    "joints.png": "Joint trajectories: reference (dashed) and response.",
    "feed_speed.png": "Planned feed speed along the path (like the paper's Fig. 5); junctions dotted.",
    "force_and_path_error.png": "Contact force against its set point, and the path error on the real wall.",
    "force_phase_plane.png": "The force loop's e–Δe plane (like Fig. 8), coloured by the controller's mode.",
    "robot_in_shell.png": "The arm in the shell at nine instants of the pass.",
    "removal_profile.png": "Material removal along the pass (Preston), relative to its maximum.",
    "removal_map.png": "Depth removed over the inner surface (arc length × angle about x), with a target:"
    " the target and the error.",
    "deputy_spiral.png": "The deputy body in the spiral: its rate, tracking error, motor torque and load.",
    "deputy_index.png": "The deputy body's index moves between passes: angle error and torque.",
}


def resolved_scenario_toml(scenario: Scenario) -> str:
    """Return the scenario as TOML, headed by the version and the seed (reloadable)."""
    import tomli_w

    resolved = json.loads(scenario.model_dump_json(exclude_none=True))
    head = (
        f"# resolved scenario of a polishbot {__version__} run (seed {scenario.seed}); SI units and\n"
        "# radians, the unit in each key's name or in the field's documentation\n"
    )
    return head + tomli_w.dumps(resolved)


#: The time base of the logged rows, written at the head of the CSV and in the Parquet metadata.
TIME_BASE = (
    "row k: t_s = k*dt; the state (joints, force, wall mode, tool) measured at t_s, and what the "
    "loop commanded at that sample (references, bite, motor forces held over [t_s, t_s + dt))"
)
#: The phases by name, as in the ``phase`` column.
PHASE_NAMES = PHASES


def timeseries(result: JobResult, t0: float = 0.0, pass_index: int = 0, angle: float = 0.0) -> dict[str, Any]:
    """Return the job's time series as columns, the unit in each name (mm and deg at this edge):
    the plan's and the pass's columns, then every logged field's (:data:`~polishbot.sim.loop.log.LOG`'s
    ``columns``, :func:`~polishbot.sim.loop.log.export_columns`), then the path error, the force
    loop's mode and the deputy body's; the time base is :data:`TIME_BASE`."""
    log = result.log
    n = len(log.t)
    plan = log.plan_index if log.plan_index is not None else np.arange(n)
    phase = log.phase if log.phase is not None else np.full(n, POLISH, dtype=np.int8)
    traj = result.trajectory
    dep = log.deputy
    shell = dep[:, DL.phi] if dep is not None else np.full(n, angle)
    logged = export_columns(log)
    for f in spec(LOG):  # a field the run did not log (a test's log, no sensing): zeros
        for name, _ in f.columns:
            logged.setdefault(name, np.zeros(n, dtype=np.int64 if f.dtype == "bool" else np.float64))
    logged.pop("t_s")
    spiral: dict[str, Any] = {}
    if dep is not None:  # the deputy body turning the shell in the loop
        spiral = {
            "shell_rate_deg_s": units.rad_to_deg(dep[:, DL.rate]),
            "deputy_torque_Nm": dep[:, DL.torque],
            "deputy_load_Nm": dep[:, DL.load],
            "runout_shift_mm": units.m_to_mm(dep[:, DL.shift]),
        }
    return {
        "t_s": log.t + t0,
        "pass": np.full(n, pass_index, dtype=np.int64),
        "shell_angle_deg": units.rad_to_deg(shell),
        "phase": np.array([PHASE_NAMES[int(p)] for p in phase], dtype=object),
        "s_mm": units.m_to_mm(traj.s[plan]),
        "feed_mm_s": np.where(phase == POLISH, units.m_to_mm(traj.v[plan]), 0.0),
        "planned_x_mm": units.m_to_mm(traj.point[plan, 0]),
        "planned_y_mm": units.m_to_mm(traj.point[plan, 1]),
        **logged,
        "path_error_mm": units.m_to_mm(log.path_error),
        "force_mode": np.array(log.force_mode if log.force_mode else [""] * n, dtype=object),
        **spiral,
        **_footprint_columns(result),
    }


def _footprint_columns(result: JobResult) -> dict[str, Any]:
    """Return the Hertz contact's radius and peak pressure per row (none for another law)."""
    fp = result.footprint
    if fp is None:
        return {}
    return {"contact_radius_mm": units.m_to_mm(fp[0]), "peak_pressure_MPa": units.pa_to_mpa(fp[1])}


def pass_table(result: CoverageResult) -> dict[str, Any]:
    """Return one row per pass: its angle, start and the key metrics (units in the names)."""
    per = [p.metrics for p in result.passes]
    gam = [m["gamma_estimation_rms_deg"] for m in per]
    return {
        "pass": np.arange(len(per)),
        "shell_angle_deg": units.rad_to_deg(result.angles),
        "start_s": result.start_times,
        "cycle_time_s": np.array([m["cycle_time_s"] for m in per]),
        "force_error_rms_N": np.array([m["force_error_rms_N"] for m in per]),
        "force_error_max_N": np.array([m["force_error_max_N"] for m in per]),
        "path_error_rms_mm": np.array([m["path_error_rms_mm"] for m in per]),
        "contact_fraction": np.array([m["contact_fraction"] for m in per]),
        "gamma_estimation_rms_deg": np.array([-1.0 if g is None else g for g in gam]),
        "faults": np.array([sum(m["faults"].values()) for m in per]),
    }


def write_measured_profile(path: Path, points: np.ndarray, sigma: np.ndarray) -> None:
    """Write the measured profile as ``x_mm,y_mm,sigma_mm`` (it reloads as a drawing), to the
    nanometre, points that would print the same left out."""
    pts, sig = units.m_to_mm(points), units.m_to_mm(sigma)
    rows = [f"{x:.6f},{y:.6f}" for x, y in pts]
    keep = [0] + [i for i in range(1, len(rows)) if rows[i] != rows[i - 1]]
    body = "\n".join(f"{rows[i]},{sig[i]:.6f}" for i in keep)
    path.write_text("x_mm,y_mm,sigma_mm\n" + body + "\n", encoding="utf-8")


def write_scan_abort_folder(out: str | os.PathLike[str], scenario: Scenario, summary: dict[str, Any]) -> Path:
    """Write the folder of a job stopped because its scan found no wall: the resolved scenario,
    the summary, the robot's MCAP (nothing moved) and a report saying why (atomically)."""
    toml_text = resolved_scenario_toml(scenario)
    title = f"polishbot {__version__}: the job (seed {scenario.seed}) — ABORTED"
    note = f"ABORTED: {summary['abort_reason']['message']}. Nothing was planned or polished."
    target = Path(out)
    with atomic_directory(target) as tmp:
        (tmp / "scenario.toml").write_text(toml_text, encoding="utf-8")
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2), encoding="utf-8")
        write_description_mcap(tmp / "run.mcap", scenario)
        write_bag_metadata(tmp / "run.mcap")
        (tmp / "report.html").write_text(html_report(title, summary, {}, toml_text, [note]), encoding="utf-8")
    return target


def _concat(tables: list[dict[str, Any]]) -> dict[str, Any]:
    return {k: np.concatenate([t[k] for t in tables]) for k in tables[0]}


def write_run_folder(out: str | os.PathLike[str], result: JobResult | CoverageResult) -> Path:
    """Write the run folder of ``result`` at ``out`` (atomically; ``out`` must not exist)."""
    from polishbot.report.job_plots import plot_coverage, plot_job

    if isinstance(result, CoverageResult):
        scenario = result.scenario
        table = _concat(
            [
                timeseries(p, float(t0), i, float(a))
                for i, (p, t0, a) in enumerate(
                    zip(result.passes, result.start_times, result.angles, strict=True)
                )
            ]
        )
        figures = {**plot_job(result.passes[0]), **plot_coverage(result)}
        if result.spiral is not None:
            turns = result.metrics.get("spiral_turns", 0.0)
            animation = animation_html(
                animation_data(result.passes[0]),
                "The spiral in the arm's plane (the shell turning about x under it); run.mcap turns it.",
            )
            title = (
                f"polishbot {__version__}: full coverage, a spiral of {turns:.0f} turns "
                f"(seed {scenario.seed})"
            )
            notes = [
                "One closed-loop pass with the deputy body turning the shell: the figures of the "
                "pass, the removal map over the whole surface (with the target and the error when "
                "there is one) and the deputy body's motion; the time series carry the shell's "
                "angle and the deputy body's torque at every sample.",
            ]
        else:
            animation = animation_html(
                animation_data(result.passes[0]),
                "The first pass (the deputy body at 0°); run.mcap holds every pass.",
            )
            title = (
                f"polishbot {__version__}: full coverage, {len(result.passes)} passes (seed {scenario.seed})"
            )
            notes = [
                "The figures of the single pass show the first pass; the removal map and the index "
                "moves cover all of them. Time series: every pass, on the job's clock; passes.csv: "
                "each pass's metrics.",
            ]
    else:
        scenario = result.scenario
        table = timeseries(result)
        figures = plot_job(result)
        animation = animation_html(animation_data(result))
        title = f"polishbot {__version__}: the polishing job (seed {scenario.seed})"
        notes = []
    metrics: dict[str, Any] = result.metrics
    if metrics.get("status") == "aborted":
        r = metrics["abort_reason"]
        where = f" (pass {r['pass']})" if "pass" in r else ""
        notes.insert(
            0,
            f"ABORTED by the supervisor{where}: {r['message']} at t = {r['t_s']:.3f} s, "
            f"s = {r['s_mm']:.1f} mm; "
            "the tool retracted along the wall's normal and the job stopped. Everything up to the "
            "retract's end is in this folder.",
        )
        title += " — ABORTED"
    toml_text = resolved_scenario_toml(scenario)
    target = Path(out)
    comment = [
        f"polishbot {__version__} time series (seed {scenario.seed}); units in the column names",
        f"time base: {TIME_BASE}",
    ]
    meta = {"polishbot_version": __version__, "seed": str(scenario.seed), "time_base": TIME_BASE}
    columns = arrow_table(table)  # (converted once for both formats)
    with atomic_directory(target) as tmp, ThreadPoolExecutor(1, "polishbot-tables") as background:
        # The time series (a full coverage's CSV is 760 MB of numbers that pyarrow formats with
        # the GIL free) are written while this thread draws the figures and the MCAP; awaited
        # before the folder is renamed into place, their error raised here.
        tables = background.submit(_write_timeseries, tmp, columns, comment, meta)
        (tmp / "scenario.toml").write_text(toml_text, encoding="utf-8")
        (tmp / "summary.json").write_text(json.dumps(metrics, indent=2), encoding="utf-8")
        pngs = {name: png_bytes(fig) for name, fig in figures.items()}
        scan = getattr(result, "scan", None)
        if scan is not None:
            write_measured_profile(tmp / "measured_profile.csv", scan.profile.points, scan.profile.sigma)
        if isinstance(result, CoverageResult):
            write_table_csv(
                tmp / "passes.csv",
                pass_table(result),
                [f"polishbot {__version__}: one row per pass; gamma_estimation_rms_deg -1: no estimate used"],
            )
        for name, png in pngs.items():
            (tmp / name).write_bytes(png)
        write_run_mcap_file(tmp / "run.mcap", result)
        write_bag_metadata(tmp / "run.mcap")
        (tmp / "foxglove_layout.json").write_text(json.dumps(foxglove_layout(), indent=2), encoding="utf-8")
        extra = {"Passes": pass_table(result)} if isinstance(result, CoverageResult) else None
        report = html_report(title, metrics, pngs, toml_text, notes, CAPTIONS, extra, animation)
        (tmp / "report.html").write_text(report, encoding="utf-8")
        tables.result()
    return target


def _write_timeseries(folder: Path, columns: Any, comment: list[str], meta: dict[str, str]) -> None:
    write_table_csv(folder / "timeseries.csv", columns, comment)
    write_table_parquet(folder / "timeseries.parquet", columns, meta)
