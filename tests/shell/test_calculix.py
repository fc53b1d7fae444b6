"""The shell of revolution's model against an independent finite-element solver: CalculiX
(``ccx``, Debian's ``calculix-ccx``), its 8-node shells (S8R) on a 3-D mesh of the same cylinder,
driven through its input file. The test is skipped where ccx is not installed, unless
``POLISHBOT_REQUIRE_CCX`` is set (CI sets it: there a missing ccx fails)."""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from polishbot.shell.revolution import Harmonics, harmonic_modes
from tests.shell.test_revolution import NU, RHO, E, cylinder, donnell_hz

CCX = shutil.which("ccx")
pytestmark = pytest.mark.skipif(
    CCX is None and not os.environ.get("POLISHBOT_REQUIRE_CCX"),
    reason="CalculiX (ccx) is not installed: apt install calculix-ccx",
)


def ccx_cylinder_frequencies(folder: Path, R: float, L: float, t: float, modes: int) -> np.ndarray:
    """Return CalculiX's lowest frequencies [Hz] of a cylinder with shear-diaphragm ends."""
    nx, nphi = 40, 64  # S8R elements along and around
    x = np.linspace(0.0, L, 2 * nx + 1)
    phi = np.linspace(0.0, 2 * math.pi, 2 * nphi, endpoint=False)
    ids: dict[tuple[int, int], int] = {}
    lines = ["*NODE"]
    for i in range(2 * nx + 1):
        for j in range(2 * nphi):
            if i % 2 and j % 2:
                continue  # S8R has no centre node
            ids[(i, j)] = len(ids) + 1
            lines.append(f"{ids[(i, j)]},{x[i]:.10e},{R * math.cos(phi[j]):.10e},{R * math.sin(phi[j]):.10e}")
    lines.append("*ELEMENT, TYPE=S8R, ELSET=SHELL")
    e = 0
    for k in range(nx):
        for m in range(nphi):
            i, j, j2 = 2 * k, 2 * m, (2 * m + 2) % (2 * nphi)
            nodes = [
                ids[(i, j)], ids[(i + 2, j)], ids[(i + 2, j2)], ids[(i, j2)],
                ids[(i + 1, j)], ids[(i + 2, j + 1)], ids[(i + 1, j2)], ids[(i, j + 1)],
            ]  # fmt: skip
            e += 1
            lines.append(f"{e}," + ",".join(map(str, nodes)))
    ends = [n for (i, _), n in ids.items() if i in (0, 2 * nx)]
    lines += ["*NSET, NSET=ENDS"] + [",".join(map(str, ends[a : a + 12])) for a in range(0, len(ends), 12)]
    lines += [
        "*MATERIAL, NAME=M", "*ELASTIC", f"{E},{NU}", "*DENSITY", f"{RHO}",
        "*SHELL SECTION, ELSET=SHELL, MATERIAL=M", f"{t}",
        # shear diaphragms: the ends' radial and circumferential displacements (y, z) held; one
        # node held along x against the free slide
        "*BOUNDARY", "ENDS,2,3", f"{ids[(0, 0)]},1,1",
        "*STEP", "*FREQUENCY", f"{modes}", "*END STEP",
    ]  # fmt: skip
    (folder / "cyl.inp").write_text("\n".join(lines) + "\n")
    env = {**os.environ, "OMP_NUM_THREADS": "2"}
    run = subprocess.run([CCX or "ccx", "-i", "cyl"], cwd=folder, capture_output=True, text=True, env=env)
    assert run.returncode == 0 and "ERROR" not in run.stdout, run.stdout[-2000:]
    text = (folder / "cyl.dat").read_text()
    block = text.split("E I G E N V A L U E   O U T P U T")[1]
    rows = re.findall(r"^\s*\d+\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)", block, flags=re.M)
    return np.array([float(r[2]) for r in rows])  # eigenvalue, rad/time, cycles/time, imaginary


@pytest.mark.slow
def test_the_lowest_modes_of_a_cylinder_agree_with_calculix(tmp_path: Path) -> None:
    # Tolerance 3 %: both are converged shell models of the same cylinder (Sanders' thin-shell
    # theory here, CalculiX's S8R, a thick-shell element expanded to 3-D, there); Donnell–Mushtari
    # beside them.
    R, L, t = 0.3, 0.85, 0.003
    got = ccx_cylinder_frequencies(tmp_path, R, L, t, 10)
    got = got[got > 1.0]
    m = cylinder(R, L, t)
    h = Harmonics(m)
    ours = sorted(float(w) / (2 * math.pi) for n in range(1, 12) for w in harmonic_modes(m, n, 2, h)[0])
    # each of ours n >= 1 is two modes in 3-D (cos nθ and sin nθ), which the 3-D mesh splits by
    # up to 3 % (its own discretization: 64 elements around): the pairs' means compared
    pairs = got[:6].reshape(3, 2).mean(axis=1)
    np.testing.assert_allclose(pairs, ours[:3], rtol=0.03)
    lowest_closed = min(donnell_hz(R, L, t, n, 1) for n in range(2, 16))
    assert got[0] == pytest.approx(lowest_closed, rel=0.05)
