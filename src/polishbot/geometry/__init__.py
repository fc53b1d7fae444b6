"""Plane geometry shared by planning and the environment: arc-length curves, the shell and
other standard vessels, and the checks of a wall profile."""

from polishbot.geometry.curves import (
    JOINT_POSITION_TOL,
    JOINT_TANGENT_TOL,
    CircularArc,
    EllipticalArc,
    Line,
    Path,
    PathJoinError,
    Section,
    SplineCurve,
)
from polishbot.geometry.profile import ProfileError, check_profile, path_from_measured, path_from_points
from polishbot.geometry.shell import shell_inner_wall_path
from polishbot.geometry.vessels import cone_cylinder_vessel, dished_head_vessel, sphere_vessel

__all__ = [
    "JOINT_POSITION_TOL",
    "JOINT_TANGENT_TOL",
    "CircularArc",
    "EllipticalArc",
    "Line",
    "Path",
    "PathJoinError",
    "ProfileError",
    "Section",
    "SplineCurve",
    "check_profile",
    "cone_cylinder_vessel",
    "dished_head_vessel",
    "path_from_measured",
    "path_from_points",
    "shell_inner_wall_path",
    "sphere_vessel",
]
