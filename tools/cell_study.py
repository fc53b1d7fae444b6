"""The controllers judged on cells they were not tuned on (issue 32): PID, HSIC and ExtendedHSIC
each tuned with Optuna on a training set of randomized cells, then run on a disjoint test set
of cells, with the paired differences and their 95 % confidence intervals. Both sets run on the
sweep engine (Dask). Writes its section of docs/results.md (between the markers
``<!-- cells:PRESET:begin -->`` and ``<!-- cells:PRESET:end -->``) and the runs' rows to
docs/data/cells/PRESET.json.

A cell is the default job on a preset (``--preset``) with each of these drawn at random, from a
stated distribution (:func:`draw_cell`, uniform unless said):

- the force sensor: noise σ, latency (none, the preset's or twice it), the tare's residual bias, the bias's
  drift, the tool's mass and the error of the mass compensated;
- the drives: the current loops' bandwidth, the ripple, each joint's friction (a factor on the
  preset's), the encoders' bits;
- the model error: each mass, the forearm's and wrist's lengths, the damping, the payload;
- the wall: the waviness, the bumps, the part's mounting offset, and its seed and the
  sensors' seed.

The training and the test cells come from two seeded streams (disjoint by construction: a test
cell is never a training cell).

Run:  python tools/cell_study.py [--preset lab] [--train 8] [--test 100] [--trials 30]
          [--workers 2] [--seed 0] [--write]        (about 4 minutes on 2 cores)
      python tools/cell_study.py --preset lab --from-json   (the section again from the rows)
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from polishbot import __version__, plugins
from polishbot.sim.job.cell import preset_mapping
from polishbot.sim.job.scenario import Scenario, default_scenario_text
from polishbot.sweep.engine import client_for, stream_runs
from polishbot.sweep.spec import Run, run_digest
from polishbot.sweep.tune import scenario_for, tune_force_loop

ROOT = Path(__file__).resolve().parent.parent
CONTROLLERS = ("pid", "hsic", "extended-hsic")


#: The distribution :func:`draw_cell` draws from, as docs/results.md states it (U: uniform).
DISTRIBUTION = (
    "the force sensor's noise σ U(0.5, 2) × the preset's, its latency 0, 1 or 2 × the preset's"
    " (each a third), a residual bias U(−0.5, 0.5) N, the bias's drift U(0, 2) × the preset's,"
    " the tool's mass U(0.5, 2) × the preset's and the error of the mass compensated U(−10, 10) %;"
    " each current loop's bandwidth U(0.5, 2) × the preset's, each ripple U(0, 2) × the preset's,"
    " each joint's Coulomb friction U(0.5, 2) × the preset's (static 1.3 × it), rotary encoders of"
    " 17 to 22 bits (each a sixth); the masses' errors U(−10, 10) %, the forearm's and wrist's"
    " lengths U(−0.5, 0.5) %, the damping's U(−50, 50) %, a payload U(0, 0.3) kg; the wall's"
    " waviness U(0, 1) mm, 0 to 8 bumps, the part's mounting offset U(−2, 2) mm in x and y, and"
    " new seeds for the wall and the sensors"
)


def draw_cell(rng: np.random.Generator, preset: str) -> dict[str, Any]:
    """Return one random cell around the preset ``preset``: dotted scenario keys and values."""
    p = preset_mapping(preset)
    fs, act = p["force_sensor"], p["actuators"]
    u = rng.uniform
    friction = [float(f * u(0.5, 2.0)) for f in act["coulomb_friction"]]
    bits = int(rng.integers(17, 23))  # 17..22-bit rotary encoders
    return {
        "force_sensor.noise_std_N": float(fs["noise_std_N"] * u(0.5, 2.0)),
        "force_sensor.latency_s": float(fs["latency_s"]) * float(rng.integers(0, 3)),  # 0, 1 or 2×
        "force_sensor.bias_N": float(u(-0.5, 0.5)),
        "force_sensor.bias_drift_N_rts": float(fs["bias_drift_N_rts"] * u(0.0, 2.0)),
        "force_sensor.tool_mass_kg": float(fs["tool_mass_kg"] * u(0.5, 2.0)),
        "force_sensor.tool_mass_error": float(u(-0.1, 0.1)),
        "actuators.torque_bandwidth_Hz": [float(b * u(0.5, 2.0)) for b in act["torque_bandwidth_Hz"]],
        "actuators.torque_ripple": [float(u(0.0, 2.0) * r) for r in act["torque_ripple"]],
        "actuators.coulomb_friction": friction,
        "actuators.static_friction": [f * 1.3 for f in friction],
        "actuators.encoder_resolution": [
            float(act["encoder_resolution"][0]),
            2.0 * math.pi / 2**bits,
            2.0 * math.pi / 2**bits,
        ],
        "model_error.m1": float(u(-0.1, 0.1)),
        "model_error.m2": float(u(-0.1, 0.1)),
        "model_error.m3": float(u(-0.1, 0.1)),
        "model_error.l2": float(u(-0.005, 0.005)),
        "model_error.l3": float(u(-0.005, 0.005)),
        "model_error.c1": float(u(-0.5, 0.5)),
        "model_error.c2": float(u(-0.5, 0.5)),
        "model_error.c3": float(u(-0.5, 0.5)),
        "model_error.payload_kg": float(u(0.0, 0.3)),
        "deviations.waviness_amplitude": float(u(0.0, 0.001)),
        "deviations.bumps": int(rng.integers(0, 9)),
        "deviations.offset_x": float(u(-0.002, 0.002)),
        "deviations.offset_y": float(u(-0.002, 0.002)),
        "deviations.seed": int(rng.integers(0, 2**31)),
        "seed": int(rng.integers(0, 2**31)),
    }


def cells(preset: str, n: int, stream: str, seed: int) -> list[dict[str, Any]]:
    """Return ``n`` cells from the seeded stream ``stream`` ("train" or "test")."""
    tag = {"train": 1, "test": 2}[stream]
    rng = np.random.default_rng(np.random.SeedSequence([seed, tag]))
    return [draw_cell(rng, preset) for _ in range(n)]


def base_mapping(preset: str, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """Return the default job on the preset as a mapping, with the keys ``extra`` (dotted) and the
    ideal cell's gains: the search starts from them (its thresholds' factors are on the ideal's),
    so that the study does not depend on the gains the preset ships, which it tuned."""
    doc = tomllib.loads(default_scenario_text(preset))
    for key, value in (extra or {}).items():
        node = doc
        *head, last = key.split(".")
        for part in head:
            node = node.setdefault(part, {})
        node[last] = value
    sc = Scenario.from_mapping(doc, prefix=f"default scenario on {preset}: ")
    base = json.loads(sc.model_dump_json(exclude_none=True))
    for section, gains in preset_mapping("ideal")["control"].items():
        if isinstance(gains, dict):  # the controllers' sections (not [control]'s own keys)
            base["control"][section].update(gains)
    return base


def test_runs(
    base: dict[str, Any], best: dict[str, dict[str, float]], test: list[dict[str, Any]], workers: int
) -> dict[str, list[dict[str, Any]]]:
    """Return each controller's rows on the test cells, in the cells' order."""
    runs, where = [], {}
    for name, params in best.items():
        for i, cell in enumerate(test):
            text = scenario_for(base, name, params, i, cell)
            run = Run((name, i), i, run_digest(f"{text}#test", i), text)
            runs.append(run)
            where[run.run_id] = (name, i)
    rows: dict[str, list[dict[str, Any]]] = {n: [{}] * len(test) for n in best}
    with client_for(None, workers) as client:
        for run, row in stream_runs(client, runs):
            name, i = where[run.run_id]
            rows[name][i] = row
    return rows


#: The compared metrics: (label, row key, whether higher is better).
METRICS = (
    ("force error RMS [N]", "force_error_rms_N", False),
    ("force error peak [N]", "force_error_max_N", False),
    ("contact loss [%]", "contact_loss_pct", False),
    ("removal uniformity", "removal_uniformity", True),
    ("cycle time [s]", "cycle_time_s", False),
)


def _value(row: dict[str, Any], key: str) -> float:
    if key == "contact_loss_pct":
        c = row.get("contact_fraction")
        return float("nan") if c is None else 100.0 * (1.0 - float(c))
    v = row.get(key)
    return float("nan") if v is None else float(v)


def stopped(row: dict[str, Any]) -> bool:
    return row.get("status") != "completed"


def paired(a: list[float], b: list[float]) -> tuple[int, float, float, float, float]:
    """Return (n, mean of a − b, the 95 % CI's low and high, Wilcoxon's p) over the pairs where
    both are finite."""
    d = np.array([x - y for x, y in zip(a, b, strict=True) if math.isfinite(x) and math.isfinite(y)])
    if d.size < 2:
        return int(d.size), float("nan"), float("nan"), float("nan"), float("nan")
    mean, sem = float(d.mean()), float(d.std(ddof=1) / math.sqrt(d.size))
    half = float(stats.t.ppf(0.975, d.size - 1)) * sem
    p = float(stats.wilcoxon(d).pvalue) if np.any(d != 0.0) else 1.0
    return int(d.size), mean, mean - half, mean + half, p


def _finite_pairs(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> tuple[list[float], list[float]]:
    """Return the two controllers' force error RMS on the cells where both completed."""
    pa, pb = [], []
    for ra, rb in zip(a, b, strict=True):
        if not stopped(ra) and not stopped(rb):
            pa.append(_value(ra, "force_error_rms_N"))
            pb.append(_value(rb, "force_error_rms_N"))
    return pa, pb


def markdown(doc: dict[str, Any]) -> str:
    pre = doc["preset"]
    lines = [
        f"## Realistic cells: the controllers judged on cells they were not tuned on ({pre})",
        "",
        f"Generated by `python tools/cell_study.py --preset {pre} --train {doc['train']} --test"
        f" {doc['test']} --trials {doc['trials']} --seed {doc['seed']}"
        + "".join(f" --set {k}={json.dumps(v)}" for k, v in doc.get("set", {}).items())
        + f" --write` (polishbot"
        f" {doc['version']}, {doc['wall_s']:.0f} s on this machine, on the sweep engine).",
        "",
        f"Each cell is the default job on the `{pre}` preset (docs/cells.md)"
        + "".join(f", `{k} = {json.dumps(v)}`" for k, v in doc.get("set", {}).items())
        + f", with its sensor, drives, model error and wall drawn at random: {DISTRIBUTION}."
        " Drawn from it:"
        f" {doc['train']} training cells, on which Optuna's TPE tuned each controller"
        f" ({doc['trials']} trials, each the mean over the training cells of the tuning's objective:"
        " the force error RMS plus penalties for stops, excursions and lost contact), and"
        f" {doc['test']} test cells from another seeded stream.",
        "",
        "| controller | tuned gains | training value [N] | test: stopped | force error RMS [N], median (IQR) |",
        "|---|---|---|---|---|",
    ]
    for name in doc["controllers"]:
        gains = ", ".join(
            f"{k} ×{v:.4g}" if k.endswith("_N") else f"{k} = {v:.4g}" for k, v in doc["best"][name].items()
        )
        rows = doc["rows"][name]
        rms = np.array([_value(r, "force_error_rms_N") for r in rows if not stopped(r)])
        q = np.percentile(rms, [25, 50, 75]) if rms.size else [float("nan")] * 3
        n_stop = sum(stopped(r) for r in rows)
        lines.append(
            f"| {name} | {gains} | {doc['value'][name]:.4f} | {n_stop} of {len(rows)} |"
            f" {q[1]:.3f} ({q[0]:.3f}–{q[2]:.3f}) |"
        )
    lines += [
        "",
        "Paired differences on the test cells (the first controller minus the second, over the cells"
        " where both completed; 95 % CI of the mean from Student's t, and Wilcoxon's signed-rank p):",
        "",
        "| pair | metric | cells | mean difference | 95 % CI | Wilcoxon p |",
        "|---|---|---|---|---|---|",
    ]
    names = doc["controllers"]
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            ra, rb = doc["rows"][a], doc["rows"][b]
            for label, key, _ in METRICS:
                va = [float("nan") if stopped(r) else _value(r, key) for r in ra]
                vb = [float("nan") if stopped(r) else _value(r, key) for r in rb]
                n, m, lo, hi, p = paired(va, vb)
                lines.append(f"| {a} − {b} | {label} | {n} | {m:+.4g} | [{lo:+.4g}, {hi:+.4g}] | {p:.2g} |")
            sa = [float(stopped(r)) for r in ra]
            sb = [float(stopped(r)) for r in rb]
            n, m, lo, hi, _ = paired(sa, sb)
            lines.append(
                f"| {a} − {b} | stopped (share of cells) | {n} | {m:+.3f} | [{lo:+.3f}, {hi:+.3f}] | – |"
            )
    lines += ["", *doc.get("verdict", []), ""]
    lines += [*stops_text(doc), "", *world_text(doc), ""]
    return "\n".join(lines)


def stops_text(doc: dict[str, Any]) -> list[str]:
    """Return what stopped on the test cells, and what those cells share, from the rows."""
    rows, names = doc["rows"], doc["controllers"]
    each = {n: {i for i, r in enumerate(rows[n]) if stopped(r)} for n in names}
    common = set.intersection(*each.values())
    out = [
        "Supervisor stops on the test cells: "
        + ", ".join(f"{n} {len(each[n])}" for n in names)
        + f"; {len(common)} cells stop under every controller."
    ]
    for i in sorted(common):
        c = doc["test_cells"][i]
        why = str(rows[names[0]][i].get("abort_reason", {}) or "")
        reason = rows[names[0]][i].get("abort_reason.message") or why[:80]
        fr = c["actuators.coulomb_friction"]
        ratio = max(
            f / p
            for f, p in zip(fr, preset_mapping(doc["preset"])["actuators"]["coulomb_friction"], strict=True)
        )
        out.append(
            f"- cell {i}: {reason}; joint friction up to {ratio:.1f}× the preset's, force-sensor"
            f" latency {c['force_sensor.latency_s'] * 1e3:.0f} ms, tool {c['force_sensor.tool_mass_kg']:.2f} kg,"
            f" path error max {rows[names[0]][i].get('path_error_max_mm', float('nan')):.2f} mm"
        )
    return out


#: Published force errors of comparable cells (docs/cells.md cites them).
PUBLISHED = (
    ("a UR5e's built-in force mode, 1–10 N (Trochimczuk et al., PMC12986919)", "0.38 N mean deviation"),
    ("research polishing rigs (e.g. MDPI Machines 13(6):493, 2025)", "±1–1.5 N"),
    ("a polishing experiment (Adv. Mech. Eng. 2021, doi 10.1177/16878140211004034)", "10 ± 3 N"),
)


def world_text(doc: dict[str, Any]) -> list[str]:
    """Return the default job's and the test cells' force errors beside the published ones."""
    rows, names = doc["rows"], doc["controllers"]
    out = ["Against the world: the force error of a real cell, published, beside this preset's."]
    out += ["", "| cell | force error |", "|---|---|"]
    out += [f"| {what} | {err} |" for what, err in PUBLISHED]
    for n in names:
        d = doc["default_job"][n]
        where = f"| polishbot, the default job on `{doc['preset']}` (seed 0), {n} |"
        if d["force_error_rms_N"] is None:  # stopped before it polished
            out.append(f"{where} none: {d['status']} before the polishing |")
            continue
        out.append(
            f"{where} RMS {d['force_error_rms_N']:.3f} N, peak error {d['force_error_max_N']:.2f} N ({d['status']}) |"
        )
    for n in names:
        rms = np.array([_value(r, "force_error_rms_N") for r in rows[n] if not stopped(r)])
        if rms.size == 0:
            out.append(f"| polishbot, the test cells, {n} | none completed |")
            continue
        q = np.percentile(rms, [5, 50, 95])
        out.append(
            f"| polishbot, {len(rms)} completed test cells, {n} | RMS median {q[1]:.3f} N (5–95 %: {q[0]:.3f}–{q[2]:.3f} N) |"
        )
    return out


def default_job(
    preset: str, best: dict[str, dict[str, float]], extra: dict[str, Any] | None = None
) -> dict[str, dict[str, Any]]:
    """Return the default job's metrics on the preset for each controller at its tuned gains."""
    from polishbot.sim.job import run_job

    base = base_mapping(preset, extra)
    out = {}
    for name, params in best.items():
        sc = Scenario.from_mapping(json.loads(scenario_for(base, name, params, 0, {})))
        m = run_job(sc).metrics
        out[name] = {
            k: m[k] for k in ("status", "force_error_rms_N", "force_error_max_N", "contact_fraction")
        }
    return out


def verdict(doc: dict[str, Any]) -> list[str]:
    """Return the sentences that say which controller wins where, from the numbers."""
    out = []
    rows = doc["rows"]
    med = {}
    for name in doc["controllers"]:
        rms = [_value(r, "force_error_rms_N") for r in rows[name] if not stopped(r)]
        med[name] = float(np.median(rms)) if rms else float("nan")
    order = sorted(med, key=lambda k: med[k])
    out.append(
        "By the median force error RMS on the test cells (each over the cells it completed): "
        + ", ".join(f"{n} {med[n]:.3f} N" for n in order)
        + "."
    )
    n, m, lo, hi, _ = paired(
        [float("nan") if stopped(r) else _value(r, "force_error_rms_N") for r in rows["hsic"]],
        [float("nan") if stopped(r) else _value(r, "force_error_rms_N") for r in rows["pid"]],
    )
    ha, pa = _finite_pairs(rows["hsic"], rows["pid"])
    w = float(stats.wilcoxon([x - y for x, y in zip(ha, pa, strict=True)]).pvalue)
    wins = sum(x < y for x, y in zip(ha, pa, strict=True))
    if math.isfinite(lo) and hi < 0:
        claim = "holds in the mean: HSIC's force error RMS is lower than PID's"
    elif math.isfinite(lo) and lo > 0:
        claim = "does not hold in the mean: PID's force error RMS is lower than HSIC's"
    else:
        claim = "is not decided in the mean: the 95 % CI of the paired difference contains zero"
    typical = "HSIC" if wins > n - wins else "PID"
    out.append(
        f"The paper's claim that HSIC improves on PID {claim} (HSIC − PID {m:+.4f} N, 95 % CI"
        f" [{lo:+.4f}, {hi:+.4f}] N over the {n} cells where both completed). Cell by cell, HSIC"
        f" is lower on {wins} of them and PID on {n - wins} (Wilcoxon's signed-rank p = {w:.2g}"
        + (
            f": {typical} is the better on the typical cell"
            if w < 0.05
            else f": {typical} is lower on more cells, but not significantly at 5 %"
        )
        + (
            ", while the mean, which the worst cells weigh, leans the other way)."
            if (typical == "PID") == (m < 0) and math.isfinite(lo) and (hi < 0 or lo > 0)
            else ")."
        )
    )
    out.append("")
    out.append("Where a difference is significant (its 95 % CI excludes zero), the better controller:")
    out.append("")
    names = doc["controllers"]
    for label, key, higher_better in METRICS:
        said = []
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                va = [float("nan") if stopped(r) else _value(r, key) for r in rows[a]]
                vb = [float("nan") if stopped(r) else _value(r, key) for r in rows[b]]
                _, md, c_lo, c_hi, _ = paired(va, vb)
                if math.isfinite(c_lo) and (c_lo > 0 or c_hi < 0):
                    a_better = (md > 0) == higher_better
                    said.append(f"{a if a_better else b} over {b if a_better else a} ({md:+.3g})")
        out.append(f"- {label}: " + ("; ".join(said) if said else "no pair differs significantly") + ".")
    said = []
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            _, md, c_lo, c_hi, _ = paired(
                [float(stopped(r)) for r in rows[a]], [float(stopped(r)) for r in rows[b]]
            )
            if math.isfinite(c_lo) and (c_lo > 0 or c_hi < 0):
                said.append(
                    f"{b if md > 0 else a} stops less than {a if md > 0 else b} ({abs(md):.0%} of cells)"
                )
    out.append("- supervisor stops: " + ("; ".join(said) if said else "no pair differs significantly") + ".")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="lab")
    ap.add_argument("--train", type=int, default=8)
    ap.add_argument("--test", type=int, default=100)
    ap.add_argument("--trials", type=int, default=30)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--write", action="store_true", help="write docs/results.md's section and docs/data/cells/"
    )
    ap.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE",
        help="a scenario key of every cell (dotted; VALUE as JSON), e.g. contact.stiffness=10000",
    )  # fmt: skip
    ap.add_argument(
        "--from-json", action="store_true", help="rewrite the section from docs/data/cells/PRESET.json"
    )
    a = ap.parse_args()
    if a.from_json:
        doc = json.loads((ROOT / "docs" / "data" / "cells" / f"{a.preset}.json").read_text(encoding="utf-8"))
        doc["verdict"] = verdict(doc)
        write(doc, a.preset)
        return
    t0 = time.perf_counter()
    extra = {k: json.loads(v) for k, v in (item.split("=", 1) for item in a.set)}
    base = base_mapping(a.preset, extra)
    train = cells(a.preset, a.train, "train", a.seed)
    test = cells(a.preset, a.test, "test", a.seed)

    def progress(controller: str, done: int, total: int) -> None:
        print(f"  {controller}: {done}/{total} trials ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)

    results = tune_force_loop(
        base, list(CONTROLLERS), trials=a.trials, seed=a.seed, workers=a.workers,
        progress=progress, cells=train,
    )  # fmt: skip
    best = {r.controller: r.best for r in results}
    print("tuned (paste into the preset's [control.*] with the factors applied):")
    for r in results:
        sec = plugins.controller(r.controller).section
        print(f"  [{sec}] {r.best} value {r.value:.4f} N on-bound {r.on_bound}")
    rows = test_runs(base, best, test, a.workers)
    doc = {
        "preset": a.preset, "train": a.train, "test": a.test, "trials": a.trials, "seed": a.seed,
        "version": __version__, "controllers": list(CONTROLLERS), "best": best,
        "value": {r.controller: r.value for r in results}, "rows": rows,
        "wall_s": time.perf_counter() - t0, "train_cells": train, "test_cells": test,
    }  # fmt: skip
    doc["default_job"] = default_job(a.preset, best, extra)
    doc["set"] = extra
    doc["verdict"] = verdict(doc)
    print(markdown(doc))
    if a.write:
        write(doc, a.preset)


def write(doc: dict[str, Any], preset: str) -> None:
    """Write the study's rows (docs/data/cells/PRESET.json) and its section of docs/results.md."""
    out = ROOT / "docs" / "data" / "cells"
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{preset}.json").write_text(
        json.dumps(doc, sort_keys=True, separators=(",", ":")) + "\n", encoding="utf-8"
    )
    results_md = ROOT / "docs" / "results.md"
    old = results_md.read_text(encoding="utf-8")
    begin, end = f"<!-- cells:{preset}:begin -->", f"<!-- cells:{preset}:end -->"
    block = f"{begin}\n{markdown(doc)}\n{end}"
    if begin in old:
        new = old[: old.index(begin)] + block + old[old.index(end) + len(end) :]
    else:
        new = old.rstrip() + "\n\n" + block + "\n"
    results_md.write_text(new, encoding="utf-8")


if __name__ == "__main__":
    main()
