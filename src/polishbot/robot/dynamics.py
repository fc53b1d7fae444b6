"""Lagrangian dynamics of the d1-θ2-θ3 arm: M(q) q̈ + C(q, q̇) q̇ + G(q) + D q̇ = τ.

The terms are derived with sympy by ``tools/derive_dynamics.py`` from the kinetic energy,
potential energy and Rayleigh dissipation of eqs. (8)-(10) (corrected, see ERRATA items 1-5),
and generated into :mod:`polishbot.robot._dynamics_generated`. q = (d1, θ2, θ3) [m, rad, rad]
with θ2, θ3 absolute angles from the x axis; τ = (F1, τ2, τ3) [N, N·m, N·m] are the generalized
forces conjugate to q (eq. 11). The motors of the relative joints deliver u = (F1, u2, u3) with
u2 = τ2 + τ3 and u3 = τ3 (ERRATA item 6); see :func:`motor_forces` and
:func:`generalized_forces`.

Every function takes one state of shape (3,) or a batch of shape (N, 3) and returns the same
leading shape.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from polishbot._threads import run_parts
from polishbot.robot import _dynamics_generated as gen
from polishbot.robot import _dynamics_kernel as _kernel
from polishbot.robot._state import Array, same_batch, split, vector
from polishbot.robot._sym3 import solve_sym3
from polishbot.robot.params import RobotParams

__all__ = [
    "bias_forces",
    "coriolis_matrix",
    "damping_forces",
    "forward_dynamics",
    "generalized_forces",
    "gravity",
    "inverse_dynamics",
    "kinetic_energy",
    "mass_matrix",
    "motor_forces",
    "potential_energy",
]


_empty = np.empty  # (the single-state fast path allocates with one lookup fewer)


def _first_inverse(*args: Any) -> bool:
    """The first single-state call of inverse_dynamics: close its kernel to other argument
    types (:func:`_kernel.closed`), put it in this stand-in's place, and run it."""
    global _inverse_one
    _inverse_one = _kernel.closed(_kernel.inverse_one)
    return bool(_inverse_one(*args))


def _first_forward(*args: Any) -> bool:
    """The first single-state call of forward_dynamics, as :func:`_first_inverse`."""
    global _forward_one
    _forward_one = _kernel.closed(_kernel.forward_one)
    return bool(_forward_one(*args))


_inverse_one: Any = _first_inverse
_forward_one: Any = _first_forward


def _geo(p: RobotParams) -> tuple[float, ...]:
    return p.dynamics_constants[:6]


def _pair(p: RobotParams, q: Any, qd: Any) -> tuple[bool, tuple[Any, ...]]:
    bq, *cq = split("q", q)
    bqd, *cqd = split("qd", qd)
    if bq != bqd or (bq and len(cq[0]) != len(cqd[0])):
        same_batch(("q", "qd"), (bq, bqd), (cq[0], cqd[0]))
    return bq, (*cq, *cqd)


def _sym3(batched: bool, m: tuple[Any, ...]) -> Array:
    m11, m12, m13, m22, m23, m33 = m
    if batched:
        out = np.empty((len(m11), 3, 3))
        out[:, 0, 0] = m11
        out[:, 0, 1] = out[:, 1, 0] = m12
        out[:, 0, 2] = out[:, 2, 0] = m13
        out[:, 1, 1] = m22
        out[:, 1, 2] = out[:, 2, 1] = m23
        out[:, 2, 2] = m33
        return out
    return np.array(((m11, m12, m13), (m12, m22, m23), (m13, m23, m33)), dtype=np.float64)


def mass_matrix(params: RobotParams, q: Any) -> Array:
    """Return the mass matrix M(q), shape (3, 3) or (N, 3, 3) [kg, kg·m, kg·m²].

    Parameters
    ----------
    params : RobotParams
        The arm.
    q : array_like, shape (3,) or (N, 3)
        Joint coordinates (d1 [m], θ2 [rad], θ3 [rad]).
    """
    batched, *cq = split("q", q)
    return _sym3(
        batched,
        gen.mass_matrix_v(*_geo(params), *cq) if batched else gen.mass_matrix_s(*_geo(params), *cq),
    )


def bias_forces(params: RobotParams, q: Any, qd: Any) -> Array:
    """Return h(q, q̇) = C(q, q̇) q̇, the Coriolis and centrifugal forces [N, N·m].

    Parameters
    ----------
    q, qd : array_like, shape (3,) or (N, 3)
        Joint coordinates [m, rad, rad] and rates [m/s, rad/s, rad/s].
    """
    batched, cols = _pair(params, q, qd)
    f = gen.bias_v if batched else gen.bias_s
    return vector(batched, *f(*_geo(params), *cols))


def coriolis_matrix(params: RobotParams, q: Any, qd: Any) -> Array:
    """Return the Christoffel matrix C(q, q̇), shape (3, 3) or (N, 3, 3), with C q̇ = h.

    With this C, Ṁ − 2C is skew-symmetric.
    """
    batched, cols = _pair(params, q, qd)
    f = gen.christoffel_v if batched else gen.christoffel_s
    entries = f(*_geo(params), *cols)
    if batched:
        return np.stack(entries, axis=-1).reshape(-1, 3, 3)
    return np.array(entries, dtype=np.float64).reshape(3, 3)


def gravity(params: RobotParams, q: Any) -> Array:
    """Return G(q) = ∂P/∂q, the gravity forces [N, N·m], for gravity g along −y."""
    batched, *cq = split("q", q)
    f = gen.gravity_v if batched else gen.gravity_s
    return vector(batched, *f(*_geo(params), params.g, *cq))


def damping_forces(params: RobotParams, qd: Any) -> Array:
    """Return ∂D/∂q̇ for the Rayleigh dissipation of eq. (10) [N, N·m].

    D = ½ c1 ḋ1² + ½ c2 θ̇2² + ½ c3 (θ̇3 − θ̇2)², so the wrist damping acts on the relative rate.
    """
    batched, *cqd = split("qd", qd)
    f = gen.damping_v if batched else gen.damping_s
    return vector(batched, *f(params.c1, params.c2, params.c3, *cqd))


def inverse_dynamics(params: RobotParams, q: Any, qd: Any, qdd: Any) -> Array:
    """Return τ = M q̈ + C q̇ + G + ∂D/∂q̇, the generalized forces (F1 [N], τ2, τ3 [N·m]).

    This is eq. (13) derived correctly (ERRATA items 3-5), damping included.

    Parameters
    ----------
    params : RobotParams
        The arm.
    q, qd, qdd : array_like, shape (3,) or (N, 3)
        Joint coordinates [m, rad], rates [m/s, rad/s] and accelerations [m/s², rad/s²].

    Examples
    --------
    >>> import numpy as np
    >>> from polishbot.robot import RobotParams, inverse_dynamics
    >>> p = RobotParams()
    >>> tau = inverse_dynamics(p, np.array([0.5, 0.0, 0.0]), np.zeros(3), np.zeros(3))
    >>> bool(np.isclose(tau[1], (p.m2 + p.m3) * p.g * p.l2))
    True
    >>> bool(np.isclose(tau[2], p.m3 * p.g * p.l3))
    True
    """
    # Fast path, compiled, for one state of float64 vectors: the kernel takes no other types
    # (TypeError) and checks the shapes, the nine inputs and τ finite (False). On any failure
    # the checked path below names the offending argument.
    out = _empty(3)
    try:
        if _inverse_one(params.dynamics_array, q, qd, qdd, out):
            return out
    except TypeError:
        pass
    bq, *cq = split("q", q)
    bqd, *cqd = split("qd", qd)
    bqdd, *cqdd = split("qdd", qdd)
    if bq or bqd or bqdd:
        same_batch(("q", "qd", "qdd"), (bq, bqd, bqdd), (cq[0], cqd[0], cqdd[0]))
        return _batch(_kernel.inverse_batch, params, q, qd, qdd)
    return vector(bq, *gen.inverse_dynamics_s(*params.dynamics_constants, *cq, *cqd, *cqdd))


def forward_dynamics(params: RobotParams, q: Any, qd: Any, tau: Any) -> Array:
    """Return q̈ = M⁻¹ (τ − C q̇ − G − ∂D/∂q̇) [m/s², rad/s²].

    Parameters
    ----------
    q, qd : array_like, shape (3,) or (N, 3)
        Joint coordinates [m, rad] and rates [m/s, rad/s].
    tau : array_like, shape (3,) or (N, 3)
        Generalized forces (F1 [N], τ2 [N·m], τ3 [N·m]) conjugate to q.

    Notes
    -----
    M is solved in closed form (adjugate over determinant); det M > 0 for every q because each
    mass is positive (M is the Gram matrix of the point masses' velocity Jacobians).
    """
    out = _empty(3)
    try:  # the fast path, as inverse_dynamics's
        if _forward_one(params.dynamics_array, q, qd, tau, out):
            return out
    except TypeError:
        pass
    bq, *cq = split("q", q)
    bqd, *cqd = split("qd", qd)
    bt, *ct = split("tau", tau)
    if bq or bqd or bt:
        same_batch(("q", "qd", "tau"), (bq, bqd, bt), (cq[0], cqd[0], ct[0]))
        return _batch(_kernel.forward_batch, params, q, qd, tau)
    m11, m12, m13, m22, m23, m33, *rhs = gen.forward_terms_s(*params.dynamics_constants, *cq, *cqd)
    b1, b2, b3 = ct[0] - rhs[0], ct[1] - rhs[1], ct[2] - rhs[2]
    return vector(bq, *solve_sym3(m11, m12, m13, m22, m23, m33, b1, b2, b3))


def _batch(kernel: Any, params: RobotParams, a: Any, b: Any, c: Any) -> Array:
    """Return the compiled ``kernel`` over the (N, 3) batches a, b, c (checked: finite, of one
    length), split across threads (:func:`polishbot._threads.run_parts`)."""
    a, b, c = (np.ascontiguousarray(x, dtype=np.float64) for x in (a, b, c))
    out = np.empty((a.shape[0], 3))
    p = params.dynamics_array
    run_parts(a.shape[0], lambda i, j: kernel(p, a[i:j], b[i:j], c[i:j], out[i:j]))
    return out


def kinetic_energy(params: RobotParams, q: Any, qd: Any) -> Array | float:
    """Return K = ½ q̇ᵀ M(q) q̇ [J], a float or shape (N,)."""
    m = mass_matrix(params, q)
    v = np.asarray(qd, dtype=np.float64)
    return 0.5 * np.einsum("...i,...ij,...j->...", v, m, v)  # type: ignore[no-any-return]


def potential_energy(params: RobotParams, q: Any) -> Array | float:
    """Return P = Σ mᵢ g yᵢ (eq. 9) [J], zero with the arm along the x axis; float or (N,)."""
    qa = np.asarray(q, dtype=np.float64)
    p = params
    return p.g * ((p.m2 + p.m3) * p.l2 * np.sin(qa[..., 1]) + p.m3 * p.l3 * np.sin(qa[..., 2]))


def motor_forces(tau: Any) -> Array:
    """Return the motor forces u = (F1, u2, u3) of the relative joints from τ = (F1, τ2, τ3).

    With θ3 absolute, the virtual work u2 δθ2 + u3 δ(θ3 − θ2) = τ2 δθ2 + τ3 δθ3 gives
    u2 = τ2 + τ3 and u3 = τ3 [N, N·m].
    """
    batched, a, b, c = split("tau", tau)
    return vector(batched, a, b + c, c)


def generalized_forces(u: Any) -> Array:
    """Return τ = (F1, τ2, τ3) from the motor forces u = (F1, u2, u3): τ2 = u2 − u3, τ3 = u3."""
    batched, a, b, c = split("u", u)
    return vector(batched, a, b - c, c)
