"""Shared test settings: under mutation testing, the quick tests first."""

from __future__ import annotations

import os

import pytest

import polishbot  # noqa: F401  (first: it names numba's cache folder before numba is imported)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Under mutation testing (mutmut names the mutant in ``MUTANT_UNDER_TEST`` and stops at the
    first failure), run the tests marked ``slow`` last, so that a mutant a quick test catches
    costs only that test."""
    if os.environ.get("MUTANT_UNDER_TEST", "").startswith("polishbot."):
        items.sort(key=lambda item: item.get_closest_marker("slow") is not None)
