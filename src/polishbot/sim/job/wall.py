"""The wall the job's plant presses on: the thin shell's (``[shell] thickness_m``), or the one
constant ``[wall_mode]``.

The shell is the real part: its meridian is the drawing file's when the drawing is a file, else
the ``[shell]``'s (the drawing "shell", and the hidden wall of an unknown one), its thickness,
material and rings from ``[shell]``. Its solution (:func:`polishbot.shell.solve_shell`) gives the
wall's oscillators at every vertex of the real wall: the vertex is carried onto the meridian (its
nearest point) and the modes found there.
"""

from __future__ import annotations

import numpy as np

from polishbot.environment import Surface
from polishbot.errors import ParameterError
from polishbot.geometry import Path
from polishbot.geometry.curves import Line
from polishbot.shell import ShellSolution, ShellSpec, solve_shell
from polishbot.sim.job.scenario import Scenario
from polishbot.sim.plant.contact import ContactParams
from polishbot.sim.plant.wall import N_WALL, WallModes

__all__ = [
    "contact_on_wall",
    "default_clamps",
    "shell_meridian",
    "shell_solution",
    "shell_spec",
    "wall_modes",
]


def shell_meridian(scenario: Scenario, drawing: Path | None) -> Path:
    """Return the real part's inner-wall meridian: the drawing file's (``drawing``), else the
    ``[shell]``'s."""
    if scenario.workpiece.is_file and drawing is not None:
        return drawing
    return scenario.shell.path()


def default_clamps(path: Path) -> tuple[tuple[float, str], ...]:
    """Return the rings that hold a part by default: the two ends of its longest cylinder (a
    straight section at constant radius), clamped; raise :class:`ParameterError` if it has none."""
    best: tuple[float, float, float] | None = None
    for sec in path.sections:
        if not isinstance(sec, Line):
            continue
        (x0, y0), (x1, y1) = sec.point(0.0), sec.point(sec.length)
        if abs(y1 - y0) <= 1e-9 * max(abs(y0), 1.0) and y0 > 0.0 and (best is None or sec.length > best[0]):
            best = (sec.length, float(min(x0, x1)), float(max(x0, x1)))
    if best is None:
        raise ParameterError(
            "shell.clamps",
            None,
            "must say where the part is held: its drawing has no cylinder whose ends would",
        )
    return ((best[1], "clamped"), (best[2], "clamped"))


def shell_spec(scenario: Scenario, drawing: Path | None = None) -> ShellSpec | None:
    """Return what the shell's solve needs for the scenario's real part (see the module), or
    None without ``[shell] thickness_m``; raise :class:`ParameterError` for values the shell
    refuses (:class:`~polishbot.shell.ShellSpec`: a thickness list not one per section, ...)."""
    sh = scenario.shell
    given = sh.thicknesses
    if given is None:
        return None
    path = shell_meridian(scenario, drawing)
    # one value for every section; a list whose length is not the sections' ShellSpec refuses
    thickness = given * len(path.sections) if len(given) == 1 else given
    supports = tuple((c.at_x_m, c.kind) for c in sh.clamps) if sh.clamps is not None else default_clamps(path)
    wall = Surface.from_path(path, name="shell")
    return ShellSpec(
        wall.s,
        wall.vertices,
        wall.tangents,
        path.joint_s,
        tuple(thickness),
        sh.solid,
        supports,
        sh.modes_max_hz,
    )


def shell_solution(scenario: Scenario, drawing: Path | None = None) -> ShellSolution | None:
    """Return the shell's solution for the scenario's real part (cached per geometry), or None
    without ``[shell] thickness_m``."""
    spec = shell_spec(scenario, drawing)
    return None if spec is None else solve_shell(spec)


def meridian_surface(spec: ShellSpec) -> Surface:
    """Return the inner wall's meridian the shell was solved on, as a :class:`Surface`."""
    return Surface(spec.points, spec.s, spec.tangents, name="shell")


def wall_modes(scenario: Scenario, spec: ShellSpec, solution: ShellSolution, real: Surface) -> WallModes:
    """Return the wall's oscillators at every vertex of the real wall ``real``: the shell's
    modes that matter there and the rest of its compliance (:meth:`ShellSolution.wall_at`, the
    vertex carried onto the meridian of ``spec``; modes above the loop's Nyquist frequency with
    the rest, quasi-statically)."""
    s, _, _ = meridian_surface(spec).closest(real.vertices)
    nyquist = 0.5 / scenario.simulation.control_period_s
    a, omega, zeta, f = solution.wall_at(np.asarray(s), scenario.shell.damping_ratio, nyquist, N_WALL - 1)
    return WallModes(a, omega, zeta, f)


def contact_on_wall(scenario: Scenario) -> ContactParams:
    """Return ``[contact]`` with the wall's material for the Hertz contact: the shell's
    (``[shell]`` material and its E, ν) where ``[contact]`` gives none of its own and the wall
    is a shell (``thickness_m``); else ``[contact]`` as it is (a wall not given is steel)."""
    c = scenario.contact
    if scenario.shell.thicknesses is None:
        return c
    solid = scenario.shell.solid
    update: dict[str, float] = {}
    if c.wall_modulus_Pa is None:
        update["wall_modulus_Pa"] = solid.youngs_modulus
    if c.wall_poisson_ratio is None:
        update["wall_poisson_ratio"] = solid.poisson_ratio
    return c.replace(**update) if update else c
