"""What every force controller shares: the interface the closed loop and the examples use, and
the class that runs a registered controller's kernels from Python.

A controller is one module (:mod:`polishbot.plugins`): its parameters' and state's layouts and
its kernels ``reset(p, s)`` and ``u = update(p, s, e)``. :class:`KernelController` holds a
parameter array and a state array of those layouts and calls the kernels on them: the same
functions the compiled loop runs (there compiled, here interpreted).
"""

from __future__ import annotations

from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from polishbot import plugins
from polishbot._validate import finite_scalar as check_finite
from polishbot._validate import positive as check_positive
from polishbot.layout import new, spec, unpack

__all__ = ["Controller", "KernelController", "check_finite", "check_positive"]


@runtime_checkable
class Controller(Protocol):
    """A sampled controller: ``update(error) -> u`` once per period ``dt`` [s].

    ``mode`` names what the last update did; ``faults`` counts inputs that were not finite
    (the controller then holds its last output).
    """

    dt: float

    def reset(self) -> None: ...

    def update(self, error: float) -> float: ...

    @property
    def mode(self) -> str: ...

    @property
    def faults(self) -> int: ...


class KernelController:
    """A registered controller (``kind``, its name in :func:`polishbot.plugins.controllers`; the
    subclass's, or given) run from Python on its parameter and state arrays (``params``,
    ``state``): ``KernelController(registration.build(keys, dt, u_max), dt, name)`` makes any.

    Its state's fields read and written by name as attributes (``c.integral``, ``c.e_prev``, ...)."""

    kind: ClassVar[str] = ""

    def __init__(self, params: npt.NDArray[np.float64], dt: float, kind: str | None = None) -> None:
        self.registration = plugins.controller(kind or self.kind)
        self.params = np.ascontiguousarray(params, dtype=np.float64)
        self.state = new(self.registration.state)
        self.dt = dt
        self.reset()

    def reset(self) -> None:
        """Return the controller to its initial state."""
        self.registration.reset(self.params, self.state)

    def update(self, error: float) -> float:
        """Return u_n for the error e_n."""
        return float(self.registration.update(self.params, self.state, float(error)))

    def __getattr__(self, name: str) -> Any:
        reg = self.__dict__.get("registration")
        if reg is not None and not name.startswith("_") and name in spec(reg.state).names:
            return unpack(reg.state, self.__dict__["state"])[name]
        raise AttributeError(f"{type(self).__name__} has no attribute {name!r}")

    def __setattr__(self, name: str, value: Any) -> None:
        reg = self.__dict__.get("registration")
        if reg is not None and name in spec(reg.state).names:
            sp = spec(reg.state)
            i = sp.start(name)
            self.__dict__["state"][i : i + sp.field(name).length] = value
            return
        super().__setattr__(name, value)

    @property
    def u(self) -> float:
        """Return the last output."""
        return float(self.state[spec(self.registration.state).start("u")])

    @property
    def mode(self) -> str:
        """Return the mode of the last update ("fault-hold" after a non-finite error)."""
        return self.registration.modes[int(self.state[spec(self.registration.state).start("mode")])]

    @property
    def faults(self) -> int:
        """Return the number of non-finite errors received since the last reset."""
        return int(self.state[spec(self.registration.state).start("faults")])
