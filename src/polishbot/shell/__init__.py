"""The workpiece's wall as a thin shell of revolution: its compliance and modes along the
meridian from its thickness, material and supports (:mod:`~polishbot.shell.model`), by finite
elements in circumferential harmonics (:mod:`~polishbot.shell.revolution`), cached per geometry
(:mod:`~polishbot.shell.cache`); the closed forms that check them (:mod:`~polishbot.shell.closed_form`)."""

from polishbot.shell.material import MATERIALS, Material, check_material
from polishbot.shell.model import SUPPORT_KINDS, ShellSolution, ShellSpec, solve_shell
from polishbot.shell.revolution import Meridian, ShellNotHeldError

__all__ = [
    "MATERIALS",
    "SUPPORT_KINDS",
    "Material",
    "Meridian",
    "ShellNotHeldError",
    "ShellSolution",
    "ShellSpec",
    "check_material",
    "solve_shell",
]
