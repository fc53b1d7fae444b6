"""Open a run's report.html in headless Chromium (driven by Playwright) as a user would, and say
what the browser saw: console errors, whether the animation advances, whether every figure
loaded; take screenshots on the way.

    python tools/report_browser.py [RUN_FOLDER]   # default: run the default job into a temp folder

writes docs/figures/report_animated.png and docs/figures/report_follow_tool.png (the screenshots
in docs/simulation.md). tests/report/test_report_browser.py calls :func:`browse` on a short job.
Chromium: Debian's ``chromium`` (/usr/bin/chromium; ``.ci/run`` installs it), or
``POLISHBOT_CHROMIUM``.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: Flags for a headless Chromium on a machine without a network or a display (as root).
FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def chromium() -> str | None:
    """Return the Chromium executable, or None if there is none."""
    path = (
        os.environ.get("POLISHBOT_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
    )
    return path


@dataclass
class Visit:
    """What the browser saw: console errors and page errors, the time label before and after
    playing, the figures (alt, loaded, width), and the screenshots taken."""

    errors: list[str] = field(default_factory=list)
    time_before: str = ""
    time_after: str = ""
    frame_before: int = -1
    frame_after: int = -1
    images: list[tuple[str, bool, int]] = field(default_factory=list)
    shots: dict[str, bytes] = field(default_factory=dict)
    requests: list[str] = field(default_factory=list)


def browse(report: Path, play_ms: int = 1500) -> Visit:
    """Open ``report`` (a file), play the animation for ``play_ms`` ms, pause, follow the tool,
    and return what was seen (see :class:`Visit`)."""
    from playwright.sync_api import sync_playwright

    exe = chromium()
    if exe is None:
        raise RuntimeError("no chromium: install Debian's chromium or set POLISHBOT_CHROMIUM")
    visit = Visit()
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=exe, args=FLAGS)
        try:
            page = browser.new_page(viewport={"width": 1100, "height": 900}, device_scale_factor=1)
            page.on("console", lambda m: visit.errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: visit.errors.append(f"page error: {e}"))
            page.on("request", lambda r: visit.requests.append(r.url))
            page.goto(report.resolve().as_uri(), wait_until="load")
            visit.time_before = page.text_content("#anim-time") or ""
            visit.frame_before = int(page.evaluate("window.polishbotAnimation.frame"))
            visit.shots["start"] = page.locator("#anim").screenshot()
            page.click("#anim-play")
            page.wait_for_timeout(play_ms)
            page.click("#anim-play")  # pause
            visit.time_after = page.text_content("#anim-time") or ""
            visit.frame_after = int(page.evaluate("window.polishbotAnimation.frame"))
            visit.shots["played"] = page.locator("#anim").screenshot()
            # Half-way through the pass, following the tool.
            page.evaluate(
                "window.polishbotAnimation.show(Math.floor(window.polishbotAnimation.frames * 0.45))"
            )
            visit.shots["middle"] = page.locator("#anim").screenshot()
            page.check("#anim-zoom")
            visit.shots["follow"] = page.locator("#anim").screenshot()
            visit.images = [
                (str(a), bool(b), int(c))
                for a, b, c in page.evaluate(
                    "Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth])"
                )
            ]
        finally:
            browser.close()
    return visit


def main(argv: list[str]) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        if argv:
            folder = Path(argv[0])
        else:
            folder = Path(tmp) / "run"
            from polishbot.cli.main import main as polishbot

            if polishbot(["simulate", "--out", str(folder)]) != 0:
                return 1
        visit = browse(folder / "report.html", play_ms=2500)
    print(f"console errors: {visit.errors or 'none'}")
    print(
        f"time: {visit.time_before!r} -> {visit.time_after!r} (frames {visit.frame_before} -> {visit.frame_after})"
    )
    print(f"figures: {sum(ok and w > 0 for _, ok, w in visit.images)} of {len(visit.images)} loaded")
    print(f"requests beyond the file: {[u for u in visit.requests if not u.startswith('file:')] or 'none'}")
    out = ROOT / "docs" / "figures"
    (out / "report_animated.png").write_bytes(visit.shots["middle"])
    (out / "report_follow_tool.png").write_bytes(visit.shots["follow"])
    print(f"wrote {out / 'report_animated.png'} and {out / 'report_follow_tool.png'}")
    return 0 if not visit.errors and visit.frame_after > visit.frame_before else 1


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
