"""The report's animated view of a job: the arm in the shell with its three beams and their
echoes, the walls (drawing, real, measured), and the force and path error with cursors that
follow a time slider. Self-contained: the data are decimated into the page as JSON and drawn
by an inline script on canvases, nothing fetched.

Units at this edge: mm, degrees, N and seconds (the data's keys say so).
"""

from __future__ import annotations

import html
import json
import math
from typing import Any

import numpy as np

from polishbot import units
from polishbot.geometry.revolve import thin_polyline
from polishbot.robot import forward_kinematics
from polishbot.sensing.array import READING
from polishbot.sim.job import JobResult

__all__ = ["MAX_FRAMES", "animation_data", "animation_html"]

#: The most frames and plot points the page carries (about 50 frames per second on the default job).
MAX_FRAMES = 1500
MAX_PLOT_POINTS = 3000


def _round(a: Any, digits: int = 3) -> list[Any]:
    """Return ``a`` rounded as nested lists (a smaller page; µm resolution in mm)."""
    out: list[Any] = np.round(np.asarray(a, dtype=np.float64), digits).tolist()
    return out


def _polyline(points: np.ndarray, step: float = 0.002) -> list[Any]:
    """Return a polyline thinned to about ``step`` [m] apart, in mm."""
    return _round(units.m_to_mm(thin_polyline(points, step)), 2)


def animation_data(result: JobResult, max_frames: int = MAX_FRAMES) -> dict[str, Any]:
    """Return the animation's data: frames of the arm and the beams, the walls and the plots."""
    log, sc = result.log, result.scenario
    robot = sc.robot
    n = len(log.t)
    step = max(1, math.ceil(n / max_frames))
    idx = np.arange(0, n, step)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    fk = forward_kinematics(robot, log.q[idx])
    carriage = np.column_stack([log.q[idx, 0], np.zeros(len(idx))])
    spec = sc.sensing.sensor
    # Each frame's beams: every sensor's last reading delivered by then.
    beams: list[list[Any]] = [[] for _ in idx]
    rd = log.readings
    if rd is not None and len(rd):
        t_frames = log.t[idx]
        for k in range(3):
            mine = rd[rd[:, READING.sensor] == k]
            if not len(mine):
                continue
            last = np.searchsorted(mine[:, READING.delivered], t_frames + 1e-12, side="right") - 1
            for f, i in enumerate(last.tolist()):
                if i < 0:
                    continue
                row = mine[i]
                fx, fy, ax, ay = (
                    row[c] for c in (READING.face_x, READING.face_y, READING.axis_x, READING.axis_y)
                )
                rng = row[READING.range]
                hit = math.isfinite(rng)
                reach = rng if hit else spec.max_range
                end = (fx + reach * ax, fy + reach * ay)
                beams[f].append([k, *_round(units.m_to_mm(np.array([fx, fy, *end])), 2), int(hit)])
    walls: dict[str, Any] = {}
    if result.drawing is not None:
        walls["drawing"] = _polyline(result.drawing.vertices)
    else:
        walls["drawing"] = _polyline(result.trajectory.point)
    if result.real_wall is not None:
        walls["real"] = _polyline(result.real_wall.vertices)
    if result.scan is not None:
        walls["measured"] = _polyline(result.scan.profile.points)
    p_step = max(1, math.ceil(n / MAX_PLOT_POINTS))
    pidx = np.arange(0, n, p_step)
    phases = ("approach", "landing", "polish", "retract")
    phase = log.phase[idx] if log.phase is not None else np.full(len(idx), 2)
    return {
        "t_s": _round(log.t[idx], 4),
        "carriage_mm": _round(units.m_to_mm(carriage), 3),
        "forearm_joint_mm": _round(units.m_to_mm(fk.forearm_joint), 3),
        "wrist_mm": _round(units.m_to_mm(fk.wrist_joint), 3),
        "tool_mm": _round(units.m_to_mm(fk.tool_centre), 3),
        "tool_axis_deg": _round(units.rad_to_deg(log.q[idx, 2]), 3),
        "phase": [phases[int(p)] for p in phase],
        # The force controller's mode while it runs (landing and polish).
        "mode": [
            log.force_mode[i] if log.force_mode and phase[f] in (1, 2) else ""
            for f, i in enumerate(idx.tolist())
        ],
        "beams": beams,
        "walls_mm": walls,
        "tool_radius_mm": float(units.m_to_mm(robot.r)),
        "big_arm_mm": float(units.m_to_mm(robot.l1)),
        "plot": {
            "t_s": _round(log.t[pidx], 4),
            "force_N": _round(log.normal_force[pidx], 3),
            "path_error_mm": _round(units.m_to_mm(log.path_error[pidx]), 4),
            "desired_force_N": float(sc.control.desired_force_N),
        },
    }


_CSS = """
#anim { border: 1px solid #ddd; padding: 0.6em; }
#anim .bar { display: flex; gap: 0.8em; align-items: center; margin: 0.4em 0; flex-wrap: wrap; }
#anim canvas { width: 100%; display: block; background: #fcfcfc; border: 1px solid #eee; }
#anim-slider { flex: 1; min-width: 200px; }
#anim-time { font-variant-numeric: tabular-nums; min-width: 16em; }
#anim .legend span { margin-right: 1em; font-size: 0.85em; }
"""

_SCRIPT = r"""
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("anim-data").textContent);
  const N = D.t_s.length, T0 = D.t_s[0], T1 = D.t_s[N - 1];
  const view = document.getElementById("anim-view"), fplot = document.getElementById("anim-force");
  const eplot = document.getElementById("anim-error"), slider = document.getElementById("anim-slider");
  const label = document.getElementById("anim-time"), play = document.getElementById("anim-play");
  const speed = document.getElementById("anim-speed"), zoom = document.getElementById("anim-zoom");
  const BEAM = ["#d33", "#e90", "#93c"];
  let frame = 0, playing = false, tPlay = T0, last = null;

  function bounds(lines) {
    let b = [Infinity, Infinity, -Infinity, -Infinity];
    for (const pts of lines) for (const p of pts) {
      b = [Math.min(b[0], p[0]), Math.min(b[1], p[1]), Math.max(b[2], p[0]), Math.max(b[3], p[1])];
    }
    return b;
  }
  const walls = D.walls_mm, wallList = Object.values(walls);
  const all = bounds(wallList.concat([D.carriage_mm]));
  function fit(ctx, w, h, b) {
    const s = Math.min(w / (b[2] - b[0]), h / (b[3] - b[1])) * 0.92;
    const cx = 0.5 * (b[0] + b[2]), cy = 0.5 * (b[1] + b[3]);
    return (p) => [w / 2 + s * (p[0] - cx), h / 2 - s * (p[1] - cy), s];
  }
  function line(ctx, pts, m) {
    ctx.beginPath();
    pts.forEach((p, i) => { const q = m(p); if (i) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]); });
    ctx.stroke();
  }
  function drawView() {
    const ctx = view.getContext("2d"), w = view.width, h = view.height;
    ctx.clearRect(0, 0, w, h);
    let b = all;
    if (zoom.checked) {
      const c = D.tool_mm[frame], r = 60;
      b = [c[0] - r * w / h, c[1] - r, c[0] + r * w / h, c[1] + r];
    }
    const m = fit(ctx, w, h, b), s = m([0, 0])[2];
    const styles = {drawing: ["#36c", [6, 4]], real: ["#111", []], measured: ["#2a5", [2, 3]]};
    for (const [name, pts] of Object.entries(walls)) {
      ctx.strokeStyle = styles[name][0]; ctx.setLineDash(styles[name][1]); ctx.lineWidth = 1.5;
      line(ctx, pts, m);
    }
    ctx.setLineDash([]);
    ctx.strokeStyle = "#bbb"; ctx.lineWidth = 1;
    line(ctx, [[all[0], 0], [all[2], 0]], m);
    for (const bm of D.beams[frame]) {
      ctx.strokeStyle = bm[5] ? BEAM[bm[0]] : "#aaa"; ctx.setLineDash(bm[5] ? [] : [4, 4]);
      ctx.lineWidth = 1.2; line(ctx, [[bm[1], bm[2]], [bm[3], bm[4]]], m);
      if (bm[5]) { const e = m([bm[3], bm[4]]); ctx.fillStyle = BEAM[bm[0]];
        ctx.beginPath(); ctx.arc(e[0], e[1], 3, 0, 2 * Math.PI); ctx.fill(); }
    }
    ctx.setLineDash([]);
    const c = D.carriage_mm[frame], j = D.forearm_joint_mm[frame];
    const wr = D.wrist_mm[frame], tl = D.tool_mm[frame];
    ctx.strokeStyle = "#777"; ctx.lineWidth = 7; line(ctx, [c, j], m);
    ctx.strokeStyle = "#36c"; ctx.lineWidth = 5; line(ctx, [j, wr], m);
    ctx.lineWidth = 4; line(ctx, [wr, tl], m);
    const tc = m(tl);
    ctx.fillStyle = "rgba(240,140,20,0.85)"; ctx.beginPath();
    ctx.arc(tc[0], tc[1], Math.max(2, D.tool_radius_mm * s), 0, 2 * Math.PI); ctx.fill();
    const a = D.tool_axis_deg[frame] * Math.PI / 180, L = 1.6 * D.tool_radius_mm;
    ctx.strokeStyle = "#000"; ctx.lineWidth = 1;
    line(ctx, [tl, [tl[0] + L * Math.cos(a), tl[1] + L * Math.sin(a)]], m);
  }
  function drawPlot(cv, ys, unit, ref) {
    const ctx = cv.getContext("2d"), w = cv.width, h = cv.height, t = D.plot.t_s;
    ctx.clearRect(0, 0, w, h);
    let lo = Math.min(...ys), hi = Math.max(...ys);
    if (ref !== null) { lo = Math.min(lo, ref); hi = Math.max(hi, ref); }
    if (hi - lo < 1e-9) hi = lo + 1;
    const X = (v) => 44 + (w - 52) * (v - T0) / Math.max(T1 - T0, 1e-9);
    const Y = (v) => h - 16 - (h - 26) * (v - lo) / (hi - lo);
    ctx.fillStyle = "#555"; ctx.font = "11px sans-serif";
    ctx.fillText(hi.toPrecision(3) + " " + unit, 2, 12); ctx.fillText(lo.toPrecision(3), 2, h - 18);
    ctx.fillText(T0.toFixed(1) + " s", 44, h - 3); ctx.fillText(T1.toFixed(1) + " s", w - 40, h - 3);
    if (ref !== null) { ctx.strokeStyle = "#999"; ctx.setLineDash([5, 4]); ctx.beginPath();
      ctx.moveTo(X(T0), Y(ref)); ctx.lineTo(X(T1), Y(ref)); ctx.stroke(); ctx.setLineDash([]); }
    ctx.strokeStyle = "#36c"; ctx.lineWidth = 1; ctx.beginPath();
    ys.forEach((v, i) => { if (i) ctx.lineTo(X(t[i]), Y(v)); else ctx.moveTo(X(t[i]), Y(v)); });
    ctx.stroke();
    const x = X(D.t_s[frame]);
    ctx.strokeStyle = "#d33"; ctx.lineWidth = 1.5;
    ctx.beginPath(); ctx.moveTo(x, 4); ctx.lineTo(x, h - 14); ctx.stroke();
  }
  function show(f) {
    frame = Math.max(0, Math.min(N - 1, f));
    slider.value = String(frame);
    label.textContent = "t = " + D.t_s[frame].toFixed(3) + " s · " + D.phase[frame] +
      (D.mode[frame] ? " · mode " + D.mode[frame] : "");
    drawView();
    drawPlot(fplot, D.plot.force_N, "N", D.plot.desired_force_N);
    drawPlot(eplot, D.plot.path_error_mm, "mm", null);
  }
  function frameAt(t) {
    let lo = 0, hi = N - 1;
    while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (D.t_s[mid] <= t) lo = mid; else hi = mid - 1; }
    return lo;
  }
  function tick(now) {
    if (!playing) return;
    if (last !== null) tPlay += (now - last) / 1000 * Number(speed.value);
    last = now;
    if (tPlay >= T1) { tPlay = T1; playing = false; play.textContent = "Play"; }
    show(frameAt(tPlay));
    if (playing) requestAnimationFrame(tick);
  }
  play.addEventListener("click", () => {
    playing = !playing; play.textContent = playing ? "Pause" : "Play";
    if (playing) {
      tPlay = frame >= N - 1 ? T0 : D.t_s[frame];
      last = null; requestAnimationFrame(tick);
    }
  });
  slider.max = String(N - 1);
  slider.addEventListener("input", () => { show(Number(slider.value)); tPlay = D.t_s[frame]; });
  zoom.addEventListener("change", () => show(frame));
  // For scripts (the browser test): show(frame), the frame count, the frame shown, whether playing.
  window.polishbotAnimation = {
    show: show, frames: N, get frame() { return frame; }, get playing() { return playing; },
  };
  show(0);
})();
"""


def animation_html(data: dict[str, Any], note: str = "") -> str:
    """Return the animated view's HTML (styles, canvases, controls, the data and the script)."""
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    note_html = f"<p class='note'>{html.escape(note)}</p>" if note else ""
    return f"""<style>{_CSS}</style>
<div id="anim">
{note_html}
<div class="bar">
  <button id="anim-play" type="button">Play</button>
  <input id="anim-slider" type="range" min="0" max="0" value="0" step="1" aria-label="time">
  <span id="anim-time">t = 0 s</span>
  <label>speed <select id="anim-speed"><option value="0.25">¼×</option><option value="1" selected>1×</option>
  <option value="4">4×</option><option value="16">16×</option></select></label>
  <label><input id="anim-zoom" type="checkbox"> follow the tool (±60 mm)</label>
</div>
<canvas id="anim-view" width="960" height="520"></canvas>
<div class="legend"><span style="color:#36c">- - drawing</span><span>— real wall</span>
<span style="color:#2a5">··· measured</span><span style="color:#d33">— beam 1</span>
<span style="color:#e90">— beam 2</span><span style="color:#93c">— beam 3</span>
<span style="color:#aaa">- - no echo</span><span style="color:#e80">● tool</span></div>
<canvas id="anim-force" width="960" height="150" aria-label="contact force"></canvas>
<canvas id="anim-error" width="960" height="150" aria-label="path error"></canvas>
<p class="note">Each beam is drawn along its axis to the range it reported (the echo comes from the
nearest wall point inside its cone, so the end may fall short of the wall); grey dashed: no echo,
drawn to the largest range. Below: the contact force against its set point (dashed) and the path
error on the real wall; the red cursor is the time shown above.</p>
</div>
<script type="application/json" id="anim-data">{payload}</script>
<script>{_SCRIPT}</script>
"""
