"""The numeric core stays importable without the CLI, plot and file-format layers."""

from __future__ import annotations

import subprocess
import sys


def test_the_core_imports_neither_click_nor_matplotlib_nor_pyarrow_nor_ezdxf() -> None:
    code = (
        "import sys\n"
        "import polishbot.robot, polishbot.geometry, polishbot.planning, polishbot.control\n"
        "import polishbot.environment, polishbot.sensing, polishbot.sim\n"
        "import polishbot.sim.job, polishbot.sim.coverage, polishbot.sim.job.compare\n"
        "bad = [m for m in ('click', 'matplotlib', 'pyarrow', 'ezdxf', 'trimesh', 'mcap', 'mcap_ros2',"
        " 'zstandard', 'playwright', 'dask', 'distributed', 'optuna',"
        " 'polishbot.cli', 'polishbot.report', 'polishbot.sweep',"
        " 'polishbot.io')"
        " if m in sys.modules]\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"the core pulled in: {out.stdout.strip()}"
