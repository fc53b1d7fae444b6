"""``polishbot export``: the robot and its workpiece for other tools (URDF with a mesh)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import click

from polishbot.cli.simulate_cmd import load_and_note_drawing, load_scenario

if TYPE_CHECKING:
    import numpy as np

    from polishbot.sim.job.scenario import Scenario


@click.group()
def export() -> None:
    """Export the model for other tools."""


@export.command("urdf")
@click.argument("file", type=click.Path(path_type=Path))
@click.option(
    "--params",
    "params_file",
    type=click.Path(path_type=Path, dir_okay=False),
    default=None,
    help="TOML file with a [robot] table (SI units); default: the scenario's robot.",
)
@click.option(
    "--config",
    "config_file",
    type=click.Path(path_type=Path, dir_okay=False),
    default=None,
    help="Scenario TOML: its robot, rangefinders, deputy body and drawing; default: the embedded job.",
)
@click.option(
    "--segments",
    type=click.IntRange(8, 1024),
    default=64,
    show_default=True,
    help="Steps about the shell's axis of the workpiece mesh.",
)
@click.option("--force", is_flag=True, help="Overwrite FILE and its mesh if they exist.")
def export_urdf(
    file: Path, params_file: Path | None, config_file: Path | None, segments: int, force: bool
) -> None:
    """Write the arm, its three rangefinders and the deputy body as URDF to FILE, and the
    workpiece's inner wall (the drawing revolved about x) as FILE's stem + _workpiece.stl beside
    it. Joints: d1, theta2 (= θ2), theta3 (= θ3 − θ2: URDF joints are relative), mount (the
    sensors' servo angle) and deputy (the shell's angle about x); world is z up."""

    from polishbot.errors import ParameterError
    from polishbot.io.urdf import (
        mesh_name_for,
        shell_config_extent,
        shell_extent,
        urdf_text,
        workpiece_mesh_stl,
        write_urdf,
    )

    mesh_path = file.with_name(mesh_name_for(file))
    for target, option in ((file, "FILE"), (mesh_path, "FILE's mesh")):
        if target.is_dir():
            raise ParameterError(option, str(target), "is a folder; a file is wanted")
        if target.exists() and not force:
            raise ParameterError(option, str(target), "exists; give --force to overwrite it")
    if not file.parent.is_dir():
        raise ParameterError("FILE", str(file), f"cannot be written: {file.parent} is not an existing folder")
    from polishbot.io import check_output_location

    check_output_location(file, "FILE")
    scenario = load_scenario(config_file, None)
    params = scenario.robot
    if params_file is not None:
        from polishbot.io import load_robot_params

        params = load_robot_params(params_file)
    points = _drawing_points(scenario, config_file)
    mesh = None if points is None else workpiece_mesh_stl(points, segments)
    d = scenario.deputy
    sh = scenario.shell
    extent = (
        shell_config_extent(sh.radius_m, sh.cylinder_length_m, sh.x0_m, sh.head_depth_m)
        if points is None
        else shell_extent(points)
    )
    text = urdf_text(
        params,
        scenario.sensing.geometry,
        deputy_inertia=d.inertia_kg_m2,
        deputy_torque_max=d.torque_max_N_m,
        deputy_speed_max=d.speed_max_rad_s,
        deputy_friction=d.friction_N_m_s,
        mesh_filename=None if mesh is None else mesh_path.name,
        shell=extent,
    )
    written = write_urdf(file, text, mesh)
    click.echo(f"wrote {written.urdf}" + (f" and {written.mesh}" if written.mesh else ""))
    if mesh is None:
        click.echo(
            "polishbot: note: the drawing is 'unknown': the workpiece link has no mesh, and the deputy "
            "body's mass lies on the [shell]'s extent",
            err=True,
        )


def _drawing_points(scenario: Scenario, config_file: Path | None) -> np.ndarray | None:
    """Return the drawing's profile points [m] for the mesh, or None for an unknown drawing."""
    from polishbot.geometry.revolve import sample_profile
    from polishbot.sim.job import drawing_path

    wp = scenario.workpiece
    if wp.drawing == "unknown":
        return None
    loaded = load_and_note_drawing(scenario, config_file.parent if config_file is not None else Path.cwd())
    return sample_profile(drawing_path(scenario, loaded.path if loaded is not None else None))
