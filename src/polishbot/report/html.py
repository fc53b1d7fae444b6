"""A self-contained HTML report: the animated view of the job, the summary, the figures (embedded
as data URIs), the faults and the resolved scenario in one file that opens in a browser with no
network (its only script is inline)."""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["html_report"]

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1000px; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.15em; margin-top: 2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.5em 0; }
td, th { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; font-size: 0.9em; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
figure { margin: 1.5em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.85em; color: #555; }
pre { background: #f6f6f6; padding: 1em; overflow-x: auto; font-size: 0.8em; }
.note { color: #555; font-size: 0.9em; }
"""


def _value(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return ", ".join(_value(x) for x in v)
    if isinstance(v, Mapping):  # e.g. the abort's reason: its fields, each with its key
        return "; ".join(f"{k}: {_value(x)}" for k, x in v.items())
    if v is None:
        return "—"
    return str(v)


def _plain(v: Any) -> Any:
    """Return a numpy scalar as the Python number it holds."""
    return v.item() if hasattr(v, "item") else v


def html_report(
    title: str,
    summary: Mapping[str, Any],
    figures: Mapping[str, bytes],
    scenario_toml: str,
    notes: Sequence[str] = (),
    captions: Mapping[str, str] | None = None,
    tables: Mapping[str, Mapping[str, Any]] | None = None,
    animation: str = "",
) -> str:
    """Return the report as one HTML document (``figures``: PNG bytes by file name; ``tables``:
    extra tables by title, each a mapping of column name to values; ``animation``: the animated
    view's HTML, :func:`polishbot.report.animation.animation_html`)."""
    esc = html.escape
    rows = []
    for key, v in summary.items():
        if key == "faults":
            continue
        rows.append(f"<tr><th>{esc(key)}</th><td class='num'>{esc(_value(v))}</td></tr>")
    faults = summary.get("faults") or {}
    fault_rows = "".join(
        f"<tr><th>{esc(k)}</th><td class='num'>{int(v)}</td></tr>" for k, v in faults.items()
    )
    figs = []
    for name, png in figures.items():
        data = base64.b64encode(png).decode("ascii")
        cap = (captions or {}).get(name, name)
        figs.append(
            f"<figure><img alt='{esc(name)}' src='data:image/png;base64,{data}'>"
            f"<figcaption>{esc(cap)}</figcaption></figure>"
        )
    note_html = "".join(f"<p class='note'>{esc(n)}</p>" for n in notes)
    extra = []
    for title_, cols in (tables or {}).items():
        names = list(cols)
        head = "".join(f"<th>{esc(n)}</th>" for n in names)
        body = "".join(
            "<tr>"
            + "".join(f"<td class='num'>{esc(_value(_plain(cols[n][i])))}</td>" for n in names)
            + "</tr>"
            for i in range(len(cols[names[0]]) if names else 0)
        )
        extra.append(f"<h2>{esc(title_)}</h2><table><tr>{head}</tr>{body}</table>")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{esc(title)}</title>
<style>{_CSS}</style></head><body>
<h1>{esc(title)}</h1>
{note_html}
{"<h2>The job, animated</h2>" + animation if animation else ""}
<h2>Summary (units in the keys)</h2>
<table>{"".join(rows)}</table>
<h2>Faults (counts by kind)</h2>
<table>{fault_rows or "<tr><td>none</td></tr>"}</table>
<h2>Figures</h2>
{"".join(figs)}
{"".join(extra)}
<h2>Resolved scenario</h2>
<pre>{esc(scenario_toml)}</pre>
<h2>Summary as JSON</h2>
<pre>{esc(json.dumps(dict(summary), indent=2))}</pre>
</body></html>
"""
