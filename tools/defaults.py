"""Every default of polishbot's configuration models, as JSON: the record that
``tests/test_defaults.py`` holds them to.

A default is part of what a number from polishbot means (a scenario that leaves a key out gets
it), so it changes only on purpose: change it, run ``python tools/defaults.py --write`` and
commit the record with the change.

    python tools/defaults.py            # print
    python tools/defaults.py --write    # write tests/data/defaults.json
"""

from __future__ import annotations

import importlib
import json
import pkgutil
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

RECORD = Path(__file__).resolve().parent.parent / "tests" / "data" / "defaults.json"


def _subclasses(cls: type) -> Iterator[type]:
    sub: type
    for sub in cls.__subclasses__():
        yield sub
        yield from _subclasses(sub)


def defaults() -> dict[str, Any]:
    """Return each configuration model that has a default for every field, by its dotted name,
    as its defaults (pydantic's JSON form)."""
    import polishbot
    from polishbot._model import FrozenModel

    for module in pkgutil.walk_packages(polishbot.__path__, "polishbot."):
        importlib.import_module(module.name)
    out: dict[str, Any] = {}
    for cls in _subclasses(FrozenModel):
        if not cls.__module__.startswith("polishbot."):
            continue
        try:
            instance = cls()
        except Exception:  # a model with a required field has no defaults to record
            continue
        out[f"{cls.__module__}.{cls.__qualname__}"] = instance.model_dump(mode="json")
    return dict(sorted(out.items()))


def main() -> int:
    text = json.dumps(defaults(), indent=1, sort_keys=True) + "\n"
    if "--write" in sys.argv[1:]:
        RECORD.parent.mkdir(parents=True, exist_ok=True)
        RECORD.write_text(text, encoding="utf-8")
        print(f"wrote {RECORD}")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
