"""The thickness study: the default vessel as a steel shell from 1.5 to 8 mm, on the lab cell,
each controller at the gains tuned for that cell ([cell] preset "lab"): the force error RMS at
the default feed; the chatter onset (the softest polishing pad, of those tried, at which the
chatter observer backs the force loop off); the safe feed (the fastest of the feeds tried at
which the pass completes, the observer never backs off and the force error RMS stays within a
tenth of the desired force). Writes docs/data/thickness.json and its section of docs/results.md
(between ``<!-- thickness:begin -->`` and ``<!-- thickness:end -->``).

Run:  python tools/thickness_study.py [--write]     (about 5 minutes on 2 cores)
"""

from __future__ import annotations

import argparse
import json
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
THICKNESS_MM = (1.5, 2.0, 3.0, 4.0, 6.0, 8.0)
CONTROLLERS = ("pid", "hsic", "extended-hsic")
#: The polishing pads tried for the chatter onset [N/m] (the default job's is 50 kN/m).
PADS = (5e4, 1e5, 1.5e5, 2e5, 3e5, 5e5)
#: The feeds tried, as multiples of the default job's (50 mm/s on the heads, 75 mm/s on the cylinder).
FEEDS = (1.0, 1.5, 2.0, 3.0, 4.0)


def _onsets(onsets: list[float | None]) -> str:
    """Say how the chatter onset moves with the thickness (in THICKNESS_MM's order)."""
    if len(set(onsets)) == 1:
        return "the same at every thickness"
    if None in onsets:
        return "not reached at some thicknesses"
    kn = [f"{k / 1e3:g}" for k in onsets if k is not None]
    ordered = [k for k in onsets if k is not None]
    if ordered == sorted(ordered) or ordered == sorted(ordered, reverse=True):
        return f"from {kn[0]} kN/m at {THICKNESS_MM[0]:g} mm to {kn[-1]} kN/m at {THICKNESS_MM[-1]:g} mm"
    return (
        f"between {min(ordered) / 1e3:g} and {max(ordered) / 1e3:g} kN/m, not in the thickness's order"
        " (a pad at the edge of chatter, which a small change tips either way)"
    )


def _scenario(t_mm: float, controller: str, pad: float, feed: float) -> Any:
    from polishbot.sim.job.scenario import Scenario, default_scenario_text

    doc = tomllib.loads(default_scenario_text())
    doc["shell"]["thickness_m"] = t_mm / 1000.0
    doc["control"]["controller"] = controller
    doc["contact"]["stiffness"] = pad
    doc["planning"]["feed_curved_m_s"] = 0.05 * feed
    doc["planning"]["feed_straight_m_s"] = 0.075 * feed
    return Scenario.model_validate(doc)


def run(case: tuple[float, str, float, float]) -> dict[str, Any]:
    """Return one run's numbers: (thickness [mm], controller, pad [N/m], feed multiple)."""
    from polishbot.sim.job import run_job

    t_mm, controller, pad, feed = case
    res = run_job(_scenario(t_mm, controller, pad, feed))
    m = res.metrics
    gain = res.log.gain_scale
    reason = m["abort_reason"]
    return {
        "thickness_mm": t_mm, "controller": controller, "pad_N_m": pad, "feed": feed,
        "status": m["status"], "what": None if reason is None else reason["what"],
        "message": None if reason is None else reason["message"],
        "force_error_rms_N": m["force_error_rms_N"],
        "backed_off": bool(gain is not None and float(gain.min()) < 1.0),
        "lowest_mode_hz": None if m["shell_modes_hz"] is None else m["shell_modes_hz"][0],
    }  # fmt: skip


def study() -> list[dict[str, Any]]:
    cases = [(t, c, 5e4, 1.0) for t in THICKNESS_MM for c in CONTROLLERS]
    cases += [(t, c, k, 1.0) for t in THICKNESS_MM for c in CONTROLLERS for k in PADS if k != 5e4]
    cases += [(t, c, 5e4, f) for t in THICKNESS_MM for c in CONTROLLERS for f in FEEDS if f != 1.0]
    with ProcessPoolExecutor(max_workers=2) as pool:
        return list(pool.map(run, cases, chunksize=4))


def quiet(r: dict[str, Any]) -> bool:
    """A run that completed, never backed off, its force error RMS within a tenth of F_d (2 N)."""
    rms = r["force_error_rms_N"]
    return r["status"] == "completed" and not r["backed_off"] and rms is not None and rms <= 2.0


def markdown(rows: list[dict[str, Any]]) -> str:
    def pick(t: float, c: str, pad: float = 5e4, feed: float = 1.0) -> dict[str, Any]:
        return next(
            r
            for r in rows
            if (r["thickness_mm"], r["controller"], r["pad_N_m"], r["feed"]) == (t, c, pad, feed)
        )

    out = [
        "### The shell's thickness (`python tools/thickness_study.py --write`)",
        "",
        "The default vessel as a steel shell, clamped at its cylinder's ends, on the lab cell, each",
        "controller at the lab preset's tuned gains (one seed). Force error RMS at the default feed",
        "and pad (50 kN/m). The chatter onset: the softest pad of",
        ", ".join(f"{k / 1e3:g}" for k in PADS) + " kN/m at which the chatter observer backs the force",
        "loop off (— none does). The safe feed: the fastest of " + ", ".join(f"×{f:g}" for f in FEEDS),
        "the default feed (50 mm/s on the heads, 75 mm/s on the cylinder) at which the pass completes,",
        "is never backed off and keeps the force error RMS within 2 N.",
        "",
        "| t [mm] | lowest mode [Hz] | controller | force error RMS [N] | chatter onset, pad [kN/m] | safe feed |",
        "|---|---|---|---|---|---|",
    ]
    for t in THICKNESS_MM:
        for c in CONTROLLERS:
            base = pick(t, c)
            onset = next((k for k in PADS if pick(t, c, pad=k)["backed_off"]), None)
            safe = [f for f in FEEDS if quiet(pick(t, c, feed=f))]
            rms = base["force_error_rms_N"]
            out.append(
                f"| {t:g} | {base['lowest_mode_hz']:.0f} | {c} | "
                + ("stopped: " + str(base["what"]) if rms is None else f"{rms:.3f}")
                + f" | {'—' if onset is None else f'{onset / 1e3:g}'} | {'none' if not safe else f'×{max(safe):g}'} |"
            )
    out.append("")
    for c in CONTROLLERS:
        rms = [pick(t, c)["force_error_rms_N"] for t in THICKNESS_MM]
        onsets = [next((k for k in PADS if pick(t, c, pad=k)["backed_off"]), None) for t in THICKNESS_MM]
        done = [v for v in rms if v is not None]
        span = f"{min(done):.3f}–{max(done):.3f} N" if done else "none completed"
        out.append(f"- {c}: force error RMS {span} from 1.5 to 8 mm; chatter onset {_onsets(onsets)}.")
    spans = []
    for c in CONTROLLERS:
        done = [v for v in (pick(t, c)["force_error_rms_N"] for t in THICKNESS_MM) if v is not None]
        spans.append((max(done) - min(done)) / min(done) if done else 1.0)
    modes = [pick(t, CONTROLLERS[0])["lowest_mode_hz"] for t in THICKNESS_MM]
    if max(spans) < 0.05:
        out += [
            "",
            f"Behind the default 50 kN/m pad the wall's thickness hardly matters here (at most {100 * max(spans):.1f} %",
            "apart): the wall under the tool is far stiffer than the pad (docs/shell.md: 1.2 × 10⁻⁶ m/N",
            "mid-cylinder at 1.5 mm of steel against the pad's 2 × 10⁻⁵ m/N), and the chatter the observer",
            f"hears is the force loop ringing against a harder pad, not a wall mode (the lowest at {min(modes):.0f}–"
            f"{max(modes):.0f} Hz).",
        ]
    else:
        out += ["", f"The thickness moves the force error RMS by up to {100 * max(spans):.0f} %."]
    stops = [r for r in rows if r["status"] != "completed"]
    out += ["", f"{len(stops)} of {len(rows)} runs stopped:"]
    kinds: dict[str, int] = {}
    for r in stops:
        kinds[str(r["what"])] = kinds.get(str(r["what"]), 0) + 1
    out.append(", ".join(f"{n} by {what}" for what, n in sorted(kinds.items())) + "." if kinds else "none.")
    return "\n".join(out)


def write(rows: list[dict[str, Any]]) -> None:
    data = ROOT / "docs" / "data"
    data.mkdir(parents=True, exist_ok=True)
    (data / "thickness.json").write_text(json.dumps(rows, sort_keys=True, indent=1) + "\n", encoding="utf-8")
    path = ROOT / "docs" / "results.md"
    old = path.read_text(encoding="utf-8")
    begin, end = "<!-- thickness:begin -->", "<!-- thickness:end -->"
    block = f"{begin}\n{markdown(rows)}\n{end}"
    if begin in old:
        new = old[: old.index(begin)] + block + old[old.index(end) + len(end) :]
    else:
        new = old.rstrip() + "\n\n" + block + "\n"
    path.write_text(new, encoding="utf-8")


def rewrite(path: Path) -> None:
    """Write the docs again from the rows ``path`` holds (docs/data/thickness.json)."""
    write(json.loads(path.read_text(encoding="utf-8")))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--write", action="store_true", help="write docs/data/thickness.json and docs/results.md")
    ap.add_argument("--from-json", type=Path, default=None, help="the rows of an earlier run, not run again")
    args = ap.parse_args()
    rows = study() if args.from_json is None else json.loads(args.from_json.read_text(encoding="utf-8"))
    print(markdown(rows))
    if args.write:
        write(rows)


if __name__ == "__main__":
    main()
