"""The array namespaces a block's equations are written against once, for both paths.

A block whose numeric and symbolic forms are the same mathematics writes each method once,
with the namespace as a keyword argument that defaults to `NUMPY`::

    def output(self, t, x, u, xp=NUMPY, p=None):
        p = self if p is None else p            # tunable parameters (symbolic: traced)
        return xp.clip(p.k * u.u, self.lo, self.hi)

    symbolic_output = symbolic(output)         # the same method, with xp=CASADI

The simulator calls ``output(t, x, u)`` (NumPy, the block's own parameters, no extra call);
the compiled mode calls ``symbolic_output(t, x, u, p=...)`` with CasADi symbols and the
block's tunable parameters as the named tuple ``p`` (`blocks.symbolic.parameter_tuple`).
Operators (``+``, ``*``, ``@``, comparisons) are the same on arrays and CasADi expressions;
what differs is spelled through ``xp`` (`Namespace`).
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

__all__ = ["Namespace", "NUMPY", "CASADI", "symbolic"]


class Namespace:
    """The operations whose NumPy and CasADi spellings differ, under one name each.

    Attributes
    ----------
    name : str
        ``"numpy"`` or ``"casadi"``.
    minimum, maximum, where, sign, abs, sqrt, sin, cos, logical_and, logical_or : callable
        Elementwise (``where(cond, a, b)``: ``np.where``, ``ca.if_else``).
    not_equal : callable
        Elementwise ``a != b`` (a 0/1 expression in CasADi).
    as_float : callable
        A 0/1 condition as floats (``cond.astype(float)``; CasADi's already is).
    dot, norm : callable
        Inner product of two vectors, Euclidean norm of one.
    matmul : callable
        Matrix times matrix or vector, the first an array (``np.ndarray.dot``: the method,
        faster than ``np.dot`` on small arrays; ``ca.mtimes``).
    concat : callable
        Vectors one after the other (``np.concatenate``, ``ca.vertcat``).
    zeros : callable
        ``zeros(n)``: a zero vector.
    vector : callable
        ``vector(a, b, c)``: a vector of these scalars (``np.array``, ``ca.vertcat``).
    copy : callable
        A copy of an array (an output must not be a view of a state); CasADi's values are
        immutable, so there the value itself.
    const : callable
        A NumPy constant as this namespace's value (itself, or ``ca.DM``).
    select : callable
        ``select(cond, a, b)`` for a scalar condition: ``a if cond else b`` (no array made;
        CasADi: ``ca.if_else``).
    length : callable
        The Euclidean length of a vector as a scalar (``math.sqrt(v.dot(v))``,
        ``ca.sqrt(ca.dot(v, v))``).
    max_excess : callable
        ``max_excess(v, limit)``: max_i (|v_i| − limit_i), ``limit`` one number for every
        element or one per element (NumPy: a float or a list, computed on Python floats).
    """

    def __init__(self, name: str, **ops: Callable[..., Any]) -> None:
        self.name = name
        for key, fn in ops.items():
            setattr(self, key, fn)

    def __repr__(self) -> str:
        return f"<array namespace {self.name}>"


def _max_excess(v: np.ndarray, limit: float | list[float]) -> float:
    """max_i (|v_i| - limit_i) on Python floats (for a few elements, several times faster than
    the array expression; the same number: rounding is monotone)."""
    vals = v.tolist()
    if isinstance(limit, float):
        return max(max(vals), -min(vals)) - limit
    return max(abs(a) - b for a, b in zip(vals, limit, strict=True))


NUMPY = Namespace(
    "numpy", minimum=np.minimum, maximum=np.maximum, where=np.where, sign=np.sign,
    abs=np.abs, sqrt=np.sqrt, sin=np.sin, cos=np.cos, logical_and=np.logical_and,
    logical_or=np.logical_or, not_equal=np.not_equal, as_float=lambda c: c.astype(float),
    dot=np.dot, matmul=np.ndarray.dot, norm=np.linalg.norm, concat=lambda *v: np.concatenate(v),
    zeros=np.zeros, vector=lambda *v: np.array(v), copy=np.ndarray.copy,
    const=lambda v: v, select=lambda c, a, b: a if c else b,
    length=lambda v: math.sqrt(v.dot(v)), max_excess=_max_excess,
)

CASADI = Namespace(
    "casadi", minimum=ca.fmin, maximum=ca.fmax,
    where=lambda c, a, b: ca.if_else(c, a, b), sign=ca.sign, abs=ca.fabs, sqrt=ca.sqrt,
    sin=ca.sin, cos=ca.cos, logical_and=ca.logic_and, logical_or=ca.logic_or,
    not_equal=lambda a, b: a != b, as_float=lambda c: ca.if_else(c, 1.0, 0.0),
    vector=lambda *v: ca.vertcat(*v), copy=lambda v: v,
    dot=ca.dot, matmul=lambda a, b: ca.mtimes(ca.DM(a) if isinstance(a, np.ndarray) else a, b),
    norm=ca.norm_2, concat=lambda *v: ca.vertcat(*v), zeros=ca.DM.zeros,
    const=lambda v: ca.DM(v), select=lambda c, a, b: ca.if_else(c, a, b),
    length=lambda v: ca.sqrt(ca.dot(v, v)),
    max_excess=lambda v, lim: ca.mmax(ca.fabs(v) - (ca.DM(lim) if isinstance(
        lim, (np.ndarray, list)) else lim)),
)


def symbolic(method: Callable[..., Any]) -> Callable[..., Any]:
    """The symbolic form of a method written once against ``xp`` (module docstring): the
    same function, called with ``xp=CASADI``."""

    if "p" in inspect.signature(method).parameters:
        def symbolic_method(self: Any, t: Any, x: Any, u: Any, p: Any = None) -> Any:
            return method(self, t, x, u, xp=CASADI, p=p)
    else:
        def symbolic_method(self: Any, t: Any, x: Any, u: Any) -> Any:
            return method(self, t, x, u, xp=CASADI)

    symbolic_method.__doc__ = f"`{method.__name__}` with CasADi arguments (one source)."
    symbolic_method.__wrapped__ = method  # type: ignore[attr-defined]
    symbolic_method.single_source = True  # type: ignore[attr-defined]
    return symbolic_method
