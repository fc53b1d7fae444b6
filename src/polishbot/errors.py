"""Exceptions shared by every part of polishbot.

Every error a user can cause derives from :class:`PolishbotError`; the CLI turns these into a
one-line message and exit code 2.
"""

from __future__ import annotations

from typing import Any

__all__ = ["ParameterError", "PolishbotError"]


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
