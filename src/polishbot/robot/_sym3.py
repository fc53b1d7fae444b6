"""The closed-form solve of a symmetric 3×3 system (private): plain float arithmetic, run by the
interpreter in the reference plant and compiled by numba in the kernels."""

from __future__ import annotations

from typing import Any


def solve_sym3(
    m11: Any, m12: Any, m13: Any, m22: Any, m23: Any, m33: Any, b1: Any, b2: Any, b3: Any
) -> tuple[Any, Any, Any]:
    """Return x with M x = b for the symmetric 3×3 M given by its upper entries (adjugate over
    determinant; floats or arrays alike). Used where M is a mass matrix, hence positive definite."""
    a11 = m22 * m33 - m23 * m23
    a12 = m13 * m23 - m12 * m33
    a13 = m12 * m23 - m13 * m22
    a22 = m11 * m33 - m13 * m13
    a23 = m12 * m13 - m11 * m23
    a33 = m11 * m22 - m12 * m12
    det = m11 * a11 + m12 * a12 + m13 * a13
    return (
        (a11 * b1 + a12 * b2 + a13 * b3) / det,
        (a12 * b1 + a22 * b2 + a23 * b3) / det,
        (a13 * b1 + a23 * b2 + a33 * b3) / det,
    )
