"""The shell tests' solutions cached in a folder of their own (never the user's cache)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest


@pytest.fixture(autouse=True)
def _shell_cache(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    folder = tmp_path_factory.getbasetemp() / "shell-cache"
    monkeypatch.setenv("POLISHBOT_SHELL_CACHE", str(folder))
    yield folder
