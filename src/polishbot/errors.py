"""Exceptions shared by every part of polishbot.

Every error a user can cause derives from :class:`PolishbotError`; the CLI turns these into a
one-line message and exit code 2.
"""

from __future__ import annotations

from typing import Any

__all__ = ["MissingDependencyError", "ParameterError", "PolishbotError", "require"]


class PolishbotError(Exception):
    """Base class of every error polishbot raises on purpose.

    Picklable with its message and attributes whatever a subclass's ``__init__`` takes, so that
    an error raised in a worker process (parallel passes, the compare matrix) reaches the caller
    intact.
    """

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (type(self), str(self), dict(self.__dict__)))


def _rebuild(cls: type[PolishbotError], message: str, state: dict[str, Any]) -> PolishbotError:
    err = cls.__new__(cls)
    Exception.__init__(err, message)
    err.__dict__.update(state)
    return err


class ParameterError(PolishbotError, ValueError):
    """An invalid parameter, argument or configuration value.

    Attributes
    ----------
    field:
        Name of the parameter, argument or config key.
    value:
        The offending value.
    rule:
        The rule it breaks, in words (e.g. ``"must be > 0"``).
    """

    def __init__(self, field: str, value: Any, rule: str) -> None:
        self.field = field
        self.value = value
        self.rule = rule
        super().__init__(f"{field} = {value!r}: {rule}")


class MissingDependencyError(PolishbotError):
    """A library an optional part of polishbot needs is not installed: the machine's to fix, not
    the input's (the CLI's exit code 4). The message names the part, the libraries and the
    install line."""


class SolverError(PolishbotError):
    """A numerical solver failed on input that passed every check (the CLI's exit code 4, as the
    machine's trouble: no value of the input is to blame). The message names the solver, what it
    was solving and what to try."""


def require(part: str, extra: str, *modules: str) -> None:
    """Raise :class:`MissingDependencyError` where any of ``modules`` cannot be imported: ``part`` (a
    command, in words) needs them, and ``pip install "polishbot[extra]"`` installs them."""
    import importlib.util

    lacking = []
    for name in modules:
        try:
            found = importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            lacking.append(name)
    if lacking:
        raise MissingDependencyError(
            f"{part} needs {' and '.join(lacking)}, not installed here: "
            f'pip install "polishbot[{extra}]" (or its libraries) installs it'
        )
