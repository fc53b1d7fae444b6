"""Plots of a job: joints, feed speed, contact force and path error, the force loop's phase
plane, the arm in the shell, the removal profile; for full coverage the removal map over the
surface and the deputy body's index moves. Lengths in mm, angles in degrees (labels say so)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from polishbot import units
from polishbot.control.example import LoopResult
from polishbot.report.control_plots import plot_phase_plane
from polishbot.report.figures import envelope
from polishbot.robot import forward_kinematics
from polishbot.sim.coverage import CoverageResult
from polishbot.sim.job import JobResult
from polishbot.sim.loop.log import DEPUTY_LOG as DL
from polishbot.sim.loop.phases import LANDING, POLISH

__all__ = ["plot_coverage", "plot_job"]


def plot_job(result: JobResult) -> dict[str, Figure]:
    """Return the job's figures by file name."""
    log, traj = result.log, result.trajectory
    figs: dict[str, Figure] = {}
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    labels = ("d1 [mm]", "θ2 [deg]", "θ3 [deg]")
    conv = (units.m_to_mm, units.rad_to_deg, units.rad_to_deg)
    for k, ax in enumerate(axes):
        ax.plot(*envelope(log.t, conv[k](log.q_ref[:, k])), "k--", lw=1, label="reference")
        ax.plot(*envelope(log.t, conv[k](log.q[:, k])), lw=1, label="joint")
        ax.set_ylabel(labels[k])
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    figs["joints.png"] = fig
    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(*envelope(traj.t, units.m_to_mm(traj.v)), lw=1.2)
    for tj in result.junction_times:
        ax.axvline(tj, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("feed speed [mm/s]")
    ax.set_title("S-curve feed along the shell (junctions dotted)")
    figs["feed_speed.png"] = fig
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    a1.plot(*envelope(log.t, log.normal_force), lw=0.8)
    a1.axhline(result.scenario.control.desired_force_N, color="k", ls="--", lw=0.8)
    a1.set_ylabel("contact force F_n [N]")
    pol = log.polishing
    a2.plot(*envelope(log.t[pol], units.m_to_mm(log.path_error[pol])), lw=0.8)
    a2.set_ylabel("path error [mm]")
    if log.phase is not None:
        for code, colour, name in (
            (0, "tab:blue", "approach"),
            (1, "tab:green", "landing"),
            (3, "tab:red", "retract"),
        ):
            rows = np.flatnonzero(log.phase == code)
            if rows.size:
                a1.axvspan(log.t[rows[0]], log.t[rows[-1]], color=colour, alpha=0.12, label=name)
        a1.legend(fontsize=8, loc="lower right")
    a2.set_xlabel("t [s]")
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
    figs["force_and_path_error.png"] = fig
    # The force loop's e–Δe plane (Fig. 8), coloured by the controller's mode, over the samples
    # where the force loop ran (the landing and the polishing).
    c = result.scenario.control
    active = (
        np.isin(log.phase, (LANDING, POLISH)) if log.phase is not None else np.ones(len(log.t), dtype=bool)
    )
    if active.any():
        fn = log.normal_force[active]
        e = c.desired_force_N - fn
        modes = tuple(m for m, a in zip(log.force_mode, active, strict=True) if a) if log.force_mode else ()
        loop = LoopResult(log.t[active], np.full_like(e, c.desired_force_N), fn, e, log.bite[active], modes)
        hsic = c.gains("hsic")  # (a controller without thresholds: the plane drawn with HSIC's)
        e_th, de_th = c.thresholds or (hsic.e_thresholds_N, hsic.de_thresholds_N)
        figs["force_phase_plane.png"] = plot_phase_plane(
            loop, e_th, de_th, f"Force error plane ({c.controller})", unit="N"
        )
    else:
        fig, ax = plt.subplots(figsize=(6, 2))
        ax.axis("off")
        ax.text(0.5, 0.5, "The force loop never ran: the job stopped before the tool touched.", ha="center")
        figs["force_phase_plane.png"] = fig
    figs["robot_in_shell.png"] = _robot_in_shell(result)
    s_bins, depth = result.removal
    fig, ax = plt.subplots(figsize=(9, 3.5))
    rel = np.asarray(depth) / max(float(np.max(depth)), 1e-300)
    ax.plot(units.m_to_mm(np.asarray(s_bins)), rel, lw=1.2)
    ax.set_xlabel("arc length along the wall s [mm]")
    ax.set_ylabel("removal / max (Preston)")
    ax.set_title(
        f"Material removal along the pass: uniformity (min/max) {result.metrics['removal_uniformity']:.2f}"
    )
    ax.grid(alpha=0.3)
    figs["removal_profile.png"] = fig
    return figs


def _robot_in_shell(result: JobResult) -> Figure:
    robot, log = result.scenario.robot, result.log
    traj = result.trajectory
    fig, ax = plt.subplots(figsize=(10, 4.5))
    wall = units.m_to_mm(traj.point)
    ax.plot(wall[:, 0], wall[:, 1], "k", lw=2, label="wall (drawing), the tool's path")
    ax.plot(wall[:, 0], -wall[:, 1], "k", lw=1, alpha=0.3)
    for k in np.linspace(0, len(log.t) - 1, 9).astype(int):
        fk = forward_kinematics(robot, log.q[k])
        d1 = float(log.q[k, 0])
        pts = np.array([[d1, 0.0], fk.forearm_joint, fk.wrist_joint, fk.tool_centre])
        ax.plot(*units.m_to_mm(pts).T, "-o", ms=3, lw=1.4, color="tab:blue")
        ax.add_patch(
            Circle(tuple(units.m_to_mm(fk.tool_centre)), units.m_to_mm(robot.r), fill=False, color="tab:red")
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title("The arm along the pass (9 poses)")
    ax.legend(fontsize=8, loc="lower right")
    return fig


def _map(
    ax: Any, result: CoverageResult, values: Any, label: str, cmap: str, limits: tuple[float, float]
) -> None:
    """Draw one map over (s [mm], φ [deg]) on ``ax`` with its colour bar."""
    s, phi, _ = result.removal_map
    img = ax.imshow(
        values.T,
        origin="lower",
        aspect="auto",
        extent=(
            float(units.m_to_mm(s[0])),
            float(units.m_to_mm(s[-1])),
            float(units.rad_to_deg(phi[0])),
            float(units.rad_to_deg(phi[-1])),
        ),
        cmap=cmap,
        vmin=limits[0],
        vmax=limits[1],
    )
    ax.figure.colorbar(img, ax=ax, label=label)
    ax.set_ylabel("angle about x φ [deg]")
    # Where the target's data does not reach: hatched, left out of the error.
    if result.target_covered is not None and not result.target_covered.all():
        ax.contourf(
            units.m_to_mm(s),
            units.rad_to_deg(phi),
            (~result.target_covered).T.astype(float),
            levels=[0.5, 1.5],
            colors="none",
            hatches=["////"],
        )
        ax.contour(
            units.m_to_mm(s), units.rad_to_deg(phi), (~result.target_covered).T.astype(float),
            levels=[0.5], colors="k", linewidths=0.6,
        )  # fmt: skip
    # The pole caps (ρ < a), where the removal is not judged.
    caps = ~result.outside_pole_caps
    for i in np.flatnonzero(np.diff(caps.astype(int)) != 0):
        ax.axvline(float(units.m_to_mm(0.5 * (s[i] + s[i + 1]))), color="w", lw=0.8, ls="--")


def plot_coverage(result: CoverageResult) -> dict[str, Figure]:
    """Return the full-coverage figures by file name: the removal map (and, with a target, the
    target and the error), and the deputy body's index moves or its motion in the spiral."""
    figs: dict[str, Figure] = {}
    m = result.removal_map[2]
    depth_um = units.m_to_um(m)
    body = depth_um[result.outside_pole_caps]
    top = float(body.max()) if body.size else float(depth_um.max())
    metrics = result.metrics
    how = (
        f"a spiral of {metrics.get('spiral_turns', 0.0):.0f} turns"
        if result.spiral is not None
        else f"{len(result.passes)} meridian passes"
    )
    rows = 1 if result.target is None else 3
    fig, axes = plt.subplots(rows, 1, figsize=(10, 3.6 * rows), sharex=True, squeeze=False)
    # Scaled to the largest depth outside the pole caps (dashed lines; inside them the removal
    # may run far above the rest, shown saturated).
    _map(axes[0, 0], result, depth_um, "depth removed [µm] (Preston)", "viridis", (0.0, max(top, 1e-12)))
    axes[0, 0].set_title(
        f"Removal over the inner surface, {how}\nmean {metrics['removal_depth_mean_um']:.3g} µm, "
        f"uniformity (min/max outside the pole caps) {metrics['removal_uniformity']:.3f}",
        fontsize=10,
    )
    if result.target is not None:
        goal_um = units.m_to_um(result.target)
        _map(
            axes[1, 0], result, goal_um, "target depth [µm]", "viridis", (0.0, max(top, float(goal_um.max())))
        )
        name = str(result.scenario.coverage.target)
        axes[1, 0].set_title(f"Target ({name if name == 'uniform' else Path(name).name})")
        judged = np.broadcast_to(result.outside_pole_caps[:, None], m.shape)
        if result.target_covered is not None:
            judged = judged & result.target_covered
        mean_goal = float(np.mean(goal_um[judged])) if judged.any() else 1.0
        # The error where the map's data covers the surface (blank elsewhere: hatched).
        err_pct = 100.0 * (depth_um - goal_um) / max(mean_goal, 1e-300)
        if result.target_covered is not None:
            err_pct = np.where(result.target_covered, err_pct, np.nan)
        span = max(5.0, float(np.max(np.abs(err_pct[judged]))) if judged.any() else 5.0)
        _map(axes[2, 0], result, err_pct, "achieved − target [% of the mean target]", "RdBu_r", (-span, span))
        uncovered = metrics.get("target_uncovered_area_pct")
        axes[2, 0].set_title(
            f"Error: RMS {metrics['removal_error_rms_pct']:.2f} %, "
            f"largest {metrics['removal_error_max_pct']:.2f} % outside the pole caps"
            + (f"; hatched: not in the map's data ({uncovered:.2f} % of the area)" if uncovered else "")
        )
    axes[-1, 0].set_xlabel("arc length along the meridian s [mm]")
    fig.tight_layout()
    figs["removal_map.png"] = fig
    dep = result.passes[0].log.deputy
    if dep is not None:
        log = result.passes[0].log
        fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
        a1.plot(*envelope(log.t, dep[:, DL.rate]), lw=0.8)
        a1.set_ylabel("shell rate φ̇ [rad/s]")
        a2.plot(*envelope(log.t, units.rad_to_deg(dep[:, DL.phi] - dep[:, DL.phi_ref]) * 3600.0), lw=0.8)
        a2.set_ylabel("tracking error [arcsec]")
        a3.plot(*envelope(log.t, dep[:, DL.torque]), lw=0.8, label="motor")
        a3.plot(*envelope(log.t, dep[:, DL.load]), lw=0.8, label="tool's friction (load)")
        a3.axhline(result.scenario.deputy.torque_max_N_m, color="r", lw=0.8, ls="--", label="limit")
        a3.set_ylabel("torque [N·m]")
        a3.set_xlabel("time [s]")
        a3.legend(fontsize=8, loc="upper right")
        a1.set_title(
            f"Deputy body in the spiral: torque peak {metrics['deputy_torque_peak_N_m']:.3g} N·m "
            f"of {result.scenario.deputy.torque_max_N_m:g}"
        )
        for ax in (a1, a2, a3):
            ax.grid(alpha=0.3)
        figs["deputy_spiral.png"] = fig
    if result.moves:
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
        for mv in result.moves:
            t = mv.t - mv.t[0]
            a1.plot(*envelope(t, units.rad_to_deg(mv.angle - mv.reference) * 3600.0), lw=0.8)
            a2.plot(*envelope(t, mv.torque), lw=0.8)
        a1.set_ylabel("angle error [arcsec]")
        a2.set_ylabel("deputy torque [N·m]")
        a2.set_xlabel("time into the index move [s]")
        a1.set_title(f"Deputy body: {len(result.moves)} index moves of {360.0 / len(result.passes):.3g}°")
        for ax in (a1, a2):
            ax.grid(alpha=0.3)
        figs["deputy_index.png"] = fig
    return figs
