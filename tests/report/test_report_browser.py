"""report.html in a real browser: headless Chromium, driven by Playwright, loads a short job's
report; no console errors, the animation advances when played, every figure loads, nothing is
fetched from the network, and the page stays small.

CI (``.ci/run``) installs Debian's chromium and sets POLISHBOT_REQUIRE_BROWSER=1, so that there
a missing browser fails instead of skipping.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType

import pytest

from polishbot.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
FAST = """seed = 2
[planning]
feeds_m_s = [0.2, 0.3, 0.2]
"""


def _tool() -> ModuleType:
    spec = importlib.util.spec_from_file_location("report_browser", ROOT / "tools" / "report_browser.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def tool() -> ModuleType:
    mod = _tool()
    required = os.environ.get("POLISHBOT_REQUIRE_BROWSER") == "1"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        if required:
            raise
        pytest.skip("playwright is not installed")
    if mod.chromium() is None:
        if required:
            pytest.fail("no chromium, and POLISHBOT_REQUIRE_BROWSER=1")
        pytest.skip("no chromium")
    return mod


def test_the_report_animates_in_chromium_without_errors(
    tool: ModuleType, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "fast.toml"
    cfg.write_text(FAST)
    out = tmp_path / "run"
    assert main(["simulate", "--config", str(cfg), "--out", str(out)]) == 0
    capsys.readouterr()
    report = out / "report.html"
    assert report.stat().st_size < 5e6
    visit = tool.browse(report)
    assert visit.errors == []
    assert visit.frame_after > visit.frame_before and visit.time_after != visit.time_before
    assert visit.time_before.startswith("t = 0.000 s")
    assert len(visit.images) >= 6 and all(ok and width > 0 for _, ok, width in visit.images), visit.images
    assert [u for u in visit.requests if not u.startswith("file:")] == []
    shots = visit.shots
    assert shots["start"] != shots["played"] != shots["middle"] != shots["follow"]
    for png in shots.values():
        assert png.startswith(b"\x89PNG")
