"""Extension in one place: the registries of force controllers, supervisor limits and contact
laws.

Each extension is one module — its parameters' and state's layouts (:mod:`polishbot.layout`),
the scenario keys it takes (a :class:`~polishbot._model.FrozenModel`), and its kernels
(:func:`polishbot.kernels.kernel`) — and one registration: a :class:`Controller`,
:class:`Limit` or :class:`ContactLaw` passed to :func:`register`. Everything else takes it from
here: the scenario's validation, the CLI's choices, ``compare``, ``tune-force``, sweeps, and the
compiled loop, which calls its kernels as first-class functions (:mod:`polishbot.kernels`), so
that it runs compiled without the loop being compiled again for it.

polishbot's own controllers, limits and contact law register themselves the same way. An
installed package adds its own through an entry point in one of the groups
``polishbot.controllers``, ``polishbot.limits`` and ``polishbot.contact_laws``, whose object is
a registration (or a sequence of them); see docs/extending.md. They are loaded at the first look
into a registry. A plugin that cannot be loaded, that is not a registration, or whose name is
taken already, is refused with :class:`PluginError` naming it and its entry point.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any, cast

import numpy as np
from numba import types

from polishbot._model import FrozenModel  # (a plugin's keys derive from it)
from polishbot._numba_cache import ENTRY_POINT_GROUPS
from polishbot.errors import PolishbotError
from polishbot.kernels import FunctionKind
from polishbot.layout import spec

__all__ = [
    "CONTACT_DEPTH",
    "CONTACT_FORCE",
    "CONTROLLER_RESET",
    "CONTROLLER_UPDATE",
    "LIMIT_CHECK",
    "ContactLaw",
    "Controller",
    "FrozenModel",
    "Limit",
    "PluginError",
    "contact_law",
    "contact_laws",
    "controller",
    "controllers",
    "limits",
    "register",
]

_ARR = types.Array(types.float64, 1, "C")
#: A controller's update: u = update(params, state, error), the state changed in place.
CONTROLLER_UPDATE = FunctionKind("controller update", types.float64(_ARR, _ARR, types.float64))
#: A controller's reset: reset(params, state), the state set to its start in place.
CONTROLLER_RESET = FunctionKind("controller reset", types.void(_ARR, _ARR))
#: A limit's check: detail = check(params, state, inputs) (0: within; the inputs'
#: layout is :data:`polishbot.sim.loop.blocks.supervisor.INPUTS`).
LIMIT_CHECK = FunctionKind("limit check", types.int64(_ARR, _ARR, _ARR))
#: A contact law's normal force F_n = force(params, δ, δ̇) [N], never negative.
CONTACT_FORCE = FunctionKind("contact force", types.float64(_ARR, types.float64, types.float64))
#: A contact law's static depth δ = depth(params, F_n) [m]: the penetration that holds F_n at rest.
CONTACT_DEPTH = FunctionKind("contact depth", types.float64(_ARR, types.float64))


class PluginError(PolishbotError):
    """A plugin that cannot be loaded or registered: the message names it and its entry point."""


@dataclass(frozen=True)
class Controller:
    """A force controller: u = update(p, s, e) once per control period.

    ``params`` and ``state`` are layouts; the state must have the fields ``u`` (the last
    output), ``mode`` (the code of the last mode, an index into ``modes``) and ``faults`` (the
    non-finite errors received). ``config`` is the model of its scenario section
    ``[control.<name>]`` (``-`` in the name as ``_``); ``build(config, dt, u_max)`` returns its
    parameters' array for control period ``dt`` [s] and output limit ``u_max``. ``tune`` names
    the config keys ``polishbot tune-force`` searches, each (low, high, log scale); a key whose
    value is a list (thresholds) is searched as a factor on the base scenario's values.
    """

    name: str
    params: Any
    state: Any
    config: type[FrozenModel]
    build: Callable[[Any, float, float], np.ndarray]
    reset: Callable[..., None]
    update: Callable[..., float]
    modes: tuple[str, ...]
    tune: dict[str, tuple[float, float, bool]] = field(default_factory=dict)
    doc: str = ""

    @property
    def section(self) -> str:
        """Return the name of the scenario's section of its keys (under ``[control]``)."""
        return self.name.replace("-", "_")


@dataclass(frozen=True)
class Limit:
    """A supervisor limit, checked every control sample in the order of registration.

    ``check(p, s, x)`` returns 0 while the inputs ``x`` are within the limit, else a positive
    detail (which joint, ...) for ``message``; it is called every sample, also when nothing may
    trip (``x[INPUTS.checking]`` is 0: the retract, or after a violation), so that it can keep
    its state (a force history). ``message(p, s, x, detail)`` (dicts of the layouts' fields)
    returns the sentence of a violation. ``build(limits, keys)`` returns its parameters' array
    from the supervisor's settings (:class:`~polishbot.sim.loop.blocks.supervisor.SupervisorLimits`:
    the force limit, the control period, ...) and its own keys (an instance of its ``config``,
    the scenario's ``[supervisor.<name>]``; None for polishbot's own, which take their keys from
    ``[supervisor]`` itself). A plugin limit the scenario does not configure is off.
    """

    name: str
    params: Any
    state: Any
    build: Callable[[Any, Any], np.ndarray]
    check: Callable[..., int]
    message: Callable[[dict[str, Any], dict[str, Any], dict[str, Any], int], str]
    config: type[FrozenModel] | None = None
    doc: str = ""

    @property
    def section(self) -> str:
        """Return the name of its scenario section (under ``[supervisor]``)."""
        return self.name.replace("-", "_")


@dataclass(frozen=True)
class ContactLaw:
    """A law of the tool–wall contact's normal force: ``force(p, δ, δ̇)`` and its static inverse
    ``depth(p, F)`` (kernels); ``build(contact)`` returns its parameters from the scenario's
    ``[contact]``; ``tangent(p, F)`` returns the stiffness and damping [N/m, N·s/m] at rest under
    the force F (the plant's stiffest rates, from which the integration's steps are chosen)."""

    name: str
    params: Any
    build: Callable[[Any], np.ndarray]
    force: Callable[..., float]
    depth: Callable[..., float]
    tangent: Callable[[np.ndarray, float], tuple[float, float]]
    doc: str = ""
    #: The first of two slots of its parameters where the plant writes, before each evaluation,
    #: the relative curvatures of the tool's sphere against the wall at the contact [1/m]:
    #: 1/r − κ_meridian and 1/r − κ_hoop, each κ positive where the wall is concave toward the
    #: tool (the Hertz law's). −1: the law does not take them.
    curvature_slot: int = -1


_REGISTRY: dict[type, dict[str, Any]] = {Controller: {}, Limit: {}, ContactLaw: {}}
_ORIGIN: dict[tuple[type, str], str] = {}
#: The modules that hold polishbot's own registrations of each kind, imported at the first look
#: into its registry (then the plugins' entry points of its group).
BUILTIN: dict[type, tuple[str, ...]] = {
    Controller: ("polishbot.control.pid", "polishbot.control.hsic", "polishbot.control.extended"),
    Limit: ("polishbot.sim.loop.limits", "polishbot.sim.loop.chatter"),
    ContactLaw: ("polishbot.sim.plant.contact",),
}
_GROUP = {Controller: ENTRY_POINT_GROUPS[0], Limit: ENTRY_POINT_GROUPS[1], ContactLaw: ENTRY_POINT_GROUPS[2]}
_loaded: set[type] = set()


def _check(item: Controller | Limit | ContactLaw, origin: str) -> None:
    """Refuse a registration whose parts do not fit (naming it and where it came from)."""
    if not item.name or not all(c.isalnum() or c in "-_" for c in item.name):
        raise PluginError(f"{origin}: the name {item.name!r} must be letters, digits, '-' and '_'")
    if isinstance(item, Controller):
        names = spec(item.state).names
        missing = [f for f in ("u", "mode", "faults") if f not in names]
        if missing:
            raise PluginError(f"{origin}: controller {item.name!r}: its state has no field {missing[0]!r}")
        if not item.modes:
            raise PluginError(f"{origin}: controller {item.name!r} names no modes")


def register(item: Controller | Limit | ContactLaw, origin: str = "polishbot") -> None:
    """Add a controller, limit or contact law to its registry; ``origin`` names where it came
    from (a plugin's entry point) in the errors."""
    kind = type(item)
    if kind not in _REGISTRY:
        raise PluginError(f"{origin}: {item!r} is not a polishbot Controller, Limit or ContactLaw")
    _check(item, origin)
    table = _REGISTRY[kind]
    if table.get(item.name) is item:  # the same registration again (a module imported twice)
        return
    if item.name in table:
        first = _ORIGIN[(kind, item.name)]
        raise PluginError(
            f"{kind.__name__.lower()} {item.name!r} is registered twice: by {first} and by {origin}"
        )
    table[item.name] = item
    _ORIGIN[(kind, item.name)] = origin


def _load(kind: type) -> None:
    """Import polishbot's own registrations of ``kind``, then the plugins' (once)."""
    if kind in _loaded:
        return
    _loaded.add(kind)
    try:
        _load_all(kind)
    except BaseException:
        _loaded.discard(kind)
        raise


def _module(item: Any) -> str:
    """Return the module an item's kernels come from."""
    fn = (
        item.update
        if isinstance(item, Controller)
        else (item.check if isinstance(item, Limit) else item.force)
    )
    return str(getattr(fn, "__module__", ""))


def _load_all(kind: type) -> None:
    for module in BUILTIN[kind]:
        importlib.import_module(module)
    # polishbot's own first, in the order of BUILTIN (whichever was imported first), then the rest.
    rank = {m: i for i, m in enumerate(BUILTIN[kind])}
    table = _REGISTRY[kind]
    ordered = sorted(table, key=lambda n: rank.get(_module(table[n]), len(rank)))
    _REGISTRY[kind] = {n: table[n] for n in ordered}
    group = _GROUP[kind]
    for ep in metadata.entry_points(group=group):
        where = f"plugin {ep.value!r} (entry point {ep.name!r} in group {group!r})"
        try:
            obj = ep.load()
        except Exception as exc:  # the plugin's own error, whatever it is
            raise PluginError(f"{where} cannot be imported: {type(exc).__name__}: {exc}") from None
        items: Iterable[Any] = obj if isinstance(obj, (list, tuple)) else (obj,)
        for item in items:
            if not isinstance(item, kind):
                raise PluginError(f"{where} is not a polishbot.plugins.{kind.__name__} but {item!r}")
            register(cast(Controller | Limit | ContactLaw, item), where)


def origin(kind: type, name: str) -> str:
    """Return where the registration ``name`` of ``kind`` came from."""
    _load(kind)
    return _ORIGIN[(kind, name)]


def controllers() -> dict[str, Controller]:
    """Return the registered controllers by name (polishbot's, then the plugins')."""
    _load(Controller)
    return dict(_REGISTRY[Controller])


def limits() -> dict[str, Limit]:
    """Return the registered supervisor limits by name, in the order they are checked."""
    _load(Limit)
    return dict(_REGISTRY[Limit])


def contact_laws() -> dict[str, ContactLaw]:
    """Return the registered contact laws by name."""
    _load(ContactLaw)
    return dict(_REGISTRY[ContactLaw])


def controller(name: str) -> Controller:
    """Return the controller ``name`` (KeyError listing the registered ones)."""
    table = controllers()
    if name not in table:
        raise KeyError(f"no controller {name!r}; registered: {', '.join(table)}")
    return table[name]


def contact_law(name: str) -> ContactLaw:
    """Return the contact law ``name`` (KeyError listing the registered ones)."""
    table = contact_laws()
    if name not in table:
        raise KeyError(f"no contact law {name!r}; registered: {', '.join(table)}")
    return table[name]
