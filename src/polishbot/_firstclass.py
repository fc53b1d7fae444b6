"""A compiled kernel handed to another kernel as a first-class function.

numba compiles a kernel's calls to another kernel into its own machine code: it types, links
and optimizes the callee's code again inside the caller, so the caller cannot compile before the
callee has, nor without paying for the callee's code once more. Handed over as a first-class
function (numba's wrapper-address protocol) instead, the callee is called through its address:
the caller is compiled against its signature alone, the two compile apart (on two processes at
a fresh install) and each is cached on its own. The call costs a few nanoseconds more.
"""

from __future__ import annotations

from typing import Any

from numba.core.types import FunctionType, WrapperAddressProtocol
from numba.experimental.function_type import _get_wrapper_address
from numba.extending import typeof_impl

__all__ = ["FirstClass"]


class FirstClass(WrapperAddressProtocol):
    """The kernel ``kernel`` (a numba dispatcher) compiled for ``signature``, as a first-class
    function; it compiles (or loads from the cache) when a kernel that takes it is first called.
    Its numba type and its address are found once: a kernel called a thousand times a run pays
    for neither again."""

    def __init__(self, kernel: Any, signature: Any) -> None:
        self.kernel = kernel
        self._signature = signature
        self.numba_type = FunctionType(signature)
        self._address = 0

    def signature(self) -> Any:
        """Return the function's numba signature."""
        return self._signature

    def __wrapper_address__(self) -> int:
        """Return the address of the kernel's C-callable wrapper for the signature."""
        if not self._address:
            self._address = int(_get_wrapper_address(self.kernel, self._signature))  # type: ignore[no-untyped-call]
        return self._address

    def __repr__(self) -> str:
        return f"FirstClass({self.kernel.py_func.__qualname__}, {self._signature})"


@typeof_impl.register(FirstClass)
def _typeof_first_class(value: FirstClass, context: Any) -> Any:
    """numba's type of a FirstClass: the one it was made with (not built again per call)."""
    return value.numba_type
