"""The thin shell's mechanics against the closed forms, and the default vessel as a shell: its
compliance and modes along the meridian, the default job on it, and a thin shell that chatters.
docs/shell.md and docs/simulation.md quote it.

Run:  python tools/shell_cases.py
"""

from __future__ import annotations

import math
import time
import tomllib

import numpy as np

from polishbot.shell import MATERIALS, solve_shell
from polishbot.shell.revolution import Harmonics, Meridian, harmonic_modes, point_compliance
from polishbot.sim.job import run_job
from polishbot.sim.job.scenario import Scenario, default_scenario_text
from polishbot.sim.job.wall import shell_spec

E, NU, RHO = 210e9, 0.3, 7850.0


def default_on_shell(**keys: object) -> Scenario:
    """Return the default job with these ``[shell]`` keys (none: on its one ``[wall_mode]``)."""
    doc = tomllib.loads(default_scenario_text())
    doc["shell"].update(keys)
    return Scenario.model_validate(doc)


def reissner_table() -> None:
    print("Clamped hemisphere, R = 0.3 m, steel: the pole's compliance against Reissner's")
    print("| t [mm] | FE [m/N] | Reissner [m/N] | FE / Reissner | harmonics | time [s] |")
    print("|---|---|---|---|---|---|")
    for t in (0.0015, 0.003, 0.006):
        a = np.linspace(0.0, math.pi / 2.0, 200)
        m = Meridian(0.3 * (1 - np.cos(a)), 0.3 * np.sin(a), np.full(199, t), E, NU, RHO, ((199, "clamped"),))
        t0 = time.perf_counter()
        c, used = point_compliance(m, [0])
        el = time.perf_counter() - t0
        r = math.sqrt(3 * (1 - NU**2)) / 4 * 0.3 / (E * t**2)
        print(f"| {t * 1e3:g} | {c[0]:.4e} | {r:.4e} | {c[0] / r:.4f} | {used} | {el:.2f} |")


def donnell_hz(R: float, L: float, t: float, n: int) -> float:
    lam = math.pi * R / L
    k = t**2 / (12.0 * R**2)
    A = np.array(
        [
            [lam**2 + (1 - NU) / 2 * n**2, (1 + NU) / 2 * lam * n, NU * lam],
            [(1 + NU) / 2 * lam * n, (1 - NU) / 2 * lam**2 + n**2, n],
            [NU * lam, n, 1 + k * (lam**2 + n**2) ** 2],
        ]
    )
    return math.sqrt(float(np.linalg.eigvalsh(A).min()) * E / (RHO * (1 - NU**2) * R**2)) / (2 * math.pi)


def cylinder_table() -> None:
    R, L, t = 0.3, 0.85, 0.003
    print(f"\nSimply supported cylinder R = {R} m, L = {L} m, t = {t * 1e3:g} mm, steel: m = 1 modes")
    print("| n | FE [Hz] | Donnell–Mushtari [Hz] | FE / Donnell |")
    print("|---|---|---|---|")
    x = np.linspace(0.0, L, 201)
    m = Meridian(x, np.full(201, R), np.full(200, t), E, NU, RHO, ((0, "diaphragm"), (200, "diaphragm")))
    h = Harmonics(m)
    for n in range(2, 10):
        f = float(harmonic_modes(m, n, 1, h)[0][0]) / (2 * math.pi)
        d = donnell_hz(R, L, t, n)
        print(f"| {n} | {f:.1f} | {d:.1f} | {f / d:.3f} |")


def vessel() -> None:
    print("\nThe default vessel (2:1 heads, R 313 mm, cylinder 850 mm), clamped at the cylinder's ends")
    print(
        "| material | t [mm] | lowest modes [Hz] (waves) | compliance: pole, knuckle, mid-cylinder [m/N] | solve [s] |"
    )
    print("|---|---|---|---|---|")
    for material in ("steel", "aluminium"):
        for t in (0.0015, 0.003, 0.006):
            sc = default_on_shell(thickness_m=t, material=material)
            spec = shell_spec(sc)
            assert spec is not None
            sol = solve_shell(spec, use_cache=False)
            knuckle = float(sc.shell.head_depth) * 1.1  # about the head's end, along the meridian
            mid = sol.s[-1] / 2
            c = np.exp(np.interp([0.0, knuckle, mid], sol.s, np.log(sol.compliance)))
            modes = ", ".join(
                f"{f:.0f} ({n})" for f, n in zip(sol.frequencies[:4], sol.harmonic[:4], strict=True)
            )
            print(
                f"| {material} | {t * 1e3:g} | {modes} | {c[0]:.2e}, {c[1]:.2e}, {c[2]:.2e} | {sol.seconds:.2f} |"
            )
    print(f"({MATERIALS['steel']}, {MATERIALS['aluminium']})")


def job() -> None:
    print("\nThe default job (lab cell, HSIC) on the constant [wall_mode] and on the steel shell")
    print("| wall | force error RMS [N] | force peak [N] | RK4 steps | status |")
    print("|---|---|---|---|---|")
    for label, sc in (
        ("[wall_mode] 3 kg at 120 Hz", default_on_shell()),
        ("shell, steel 3 mm", default_on_shell(thickness_m=0.003)),
        ("shell, steel 1.5 mm", default_on_shell(thickness_m=0.0015)),
    ):
        r = run_job(sc)
        m = r.metrics
        print(
            f"| {label} | {m['force_error_rms_N']:.3f} | {m['force_peak_N']:.2f} | {m['substeps_used']} | {m['status']} |"
        )


#: tests/sim/test_chatter.py's thin shell: aluminium 1.5 mm behind a hard pad, the ideal cell.
THIN = {"shell": {"thickness_m": 0.0015, "material": "aluminium"}}


def chatter() -> None:
    print("\nA thin aluminium shell (1.5 mm) behind a hard pad, the model's ideal cell and gains")
    print("| pad [kN/m] | observer | status | force error RMS [N] | gain at the end | reason |")
    print("|---|---|---|---|---|---|")
    for k, observer in ((2e5, False), (2e5, True), (3e5, True)):
        sc = Scenario.model_validate(
            {**THIN, "contact": {"stiffness": k}, "supervisor": {"chatter_observer": observer}}
        )
        r = run_job(sc)
        m = r.metrics
        gain = r.log.gain_scale[-1] if r.log.gain_scale is not None else 1.0
        reason = m["abort_reason"]["message"] if m["abort_reason"] else ""
        print(
            f"| {k / 1e3:g} | {'on' if observer else 'off'} | {m['status']} | {m['force_error_rms_N']:.2f} |"
            f" {gain:g} | {reason} |"
        )


if __name__ == "__main__":
    reissner_table()
    cylinder_table()
    vessel()
    job()
    chatter()
