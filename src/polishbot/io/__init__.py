"""File formats and atomic output: TOML parameter files, CSV and DXF profiles, run folders."""

from polishbot.io.atomic import (
    atomic_directory,
    check_output_location,
    leftovers,
    write_bytes_atomic,
    write_text_atomic,
)
from polishbot.io.drawing import Drawing, load_drawing, load_real_wall, load_workpiece_drawing
from polishbot.io.profile_csv import (
    ProfileFileError,
    load_profile_csv,
    read_profile_points,
    read_profile_table,
    write_profile_csv,
)
from polishbot.io.target_map import TargetFileError, load_scenario_target, load_target_map, write_target_map
from polishbot.io.toml_files import (
    ConfigFileError,
    load_robot_params,
    read_toml,
    robot_params_toml,
    save_robot_params,
)

__all__ = [
    "ConfigFileError",
    "Drawing",
    "ProfileFileError",
    "TargetFileError",
    "atomic_directory",
    "check_output_location",
    "leftovers",
    "load_drawing",
    "load_profile_csv",
    "load_real_wall",
    "load_robot_params",
    "load_scenario_target",
    "load_target_map",
    "load_workpiece_drawing",
    "read_profile_points",
    "read_profile_table",
    "read_toml",
    "robot_params_toml",
    "save_robot_params",
    "write_bytes_atomic",
    "write_profile_csv",
    "write_target_map",
    "write_text_atomic",
]
