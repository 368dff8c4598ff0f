"""Constraints σ(x) ≤ 0 written in CasADi, and compiled sets of them — eqs (16)-(17), (24)-(25).

A `Constraint` is a scalar CasADi SX expression σ(x) of a symbol vector x (the workspace
reference p*_ref for the PCA, the joint vector q for the RRS) with its constraint approaching
parameter K > 0. From it CasADi derives, once, the gradient ∇σ, the Hessian H and the modified
constraint

    φ(x, ẋ) = σ(x) + K ∇σ(x)ᵀ ẋ                                   (eqs 17 and 25)

whose sign drives the switching laws (20) and (28): a constraint is *active* when φ ≥ 0.

A `ConstraintSet` compiles N constraints on the same x into one CasADi Function evaluated
through `blocks.compiled.CompiledFunction` (preallocated buffers), returning
in one call σ (N), the gradients (n x N, one column per constraint), φ (N), the active mask
and k = Σ_active ∇σ_i (line 3 of the PCA / RRS pseudo-code). The Hessians, needed only by the
u+ bound check of `blocks.constraints.bounds`, are a second compiled Function, and the
curvatures vᵀ H_i v a third.

Vanishing gradients
-------------------
The paper assumes the gradients do not vanish near the boundary (Sections 4.1, 5.1).
A constraint whose σ does not depend on x at all (structurally zero gradient, e.g. σ_RR,p1e of
eq (36): p_1 is static) has φ = σ constant, so:

* if σ < 0 it can never become active; it is kept (names and counts match the paper) and
  listed in `ConstraintSet.constant`;
* if σ ≥ 0 no motion can ever satisfy it, and `ConstraintSet` refuses it with a
  `ParameterError` naming it.

A gradient that vanishes only at some points is left to the switching law (it adds nothing to
k, and the pseudo-code switches u off when ||k|| ≤ 1e-6) and to the bound check, which reports
such an active constraint as a transversality failure by name (`bounds.BoundResult`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np

from blocks.compiled import CompiledFunction
from blocks.core import ParameterError

__all__ = ["Constraint", "ConstraintSet", "ConstraintValues"]


def _as_symbol_vector(x: ca.SX, what: str) -> ca.SX:
    if not isinstance(x, ca.SX):
        raise ParameterError(f"{what}: x must be a casadi SX symbol vector, got {type(x).__name__}")
    if x.size2() != 1 or x.size1() < 1:
        raise ParameterError(f"{what}: x must be a column vector of symbols, got shape {x.shape}")
    if not x.is_valid_input():
        raise ParameterError(f"{what}: x must contain only distinct SX symbols (ca.SX.sym)")
    return x


class Constraint:
    """One constraint σ(x) ≤ 0 with its approaching parameter K — eqs (16)-(17), (24)-(25).

    Parameters
    ----------
    name : str
        Name used in active sets, reports and error messages (Section 7.1 uses a, b, c, d,
        p1e ... p6f, q1 ... q5, or).
    sigma : casadi.SX or float
        Scalar expression σ(x), positive iff the constraint is violated. Must be twice
        differentiable around σ = 0 (the paper's assumption) and depend on no symbol but x.
    x : casadi.SX
        Column vector of distinct SX symbols (``ca.SX.sym("p", 3)``).
    K : float
        Constraint approaching parameter K > 0 in seconds, the time constant of the braking
        when approaching the boundary (Section 6).

    Attributes
    ----------
    grad : casadi.SX
        ∇σ, n x 1.
    hessian : casadi.SX
        H = ∂²σ/∂x², n x n.
    xdot : casadi.SX
        The ẋ symbol vector of `phi`.
    phi : casadi.SX
        φ = σ + K ∇σᵀ ẋ (eqs 17, 25).
    constant : bool
        True when σ does not depend on x (its gradient is structurally zero).

    Raises
    ------
    ParameterError
        K not finite and > 0, σ not scalar, x not a symbol vector, or σ has free symbols
        not in x; the message names the constraint.
    """

    def __init__(self, name: str, sigma: ca.SX | float, x: ca.SX, K: float) -> None:
        self.name = str(name)
        what = f"Constraint {self.name!r}"
        if not self.name:
            raise ParameterError("Constraint: name must be a non-empty string")
        try:
            k = float(K)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"{what}: parameter 'K' must be a number, got {K!r}") from exc
        if not (math.isfinite(k) and k > 0):
            raise ParameterError(f"{what}: parameter 'K' must be finite and > 0, got {K!r}")
        self.K = k
        self.x = _as_symbol_vector(x, what)
        try:
            s = ca.SX(sigma)
        except (TypeError, NotImplementedError, RuntimeError) as exc:
            raise ParameterError(
                f"{what}: sigma must be a casadi SX expression, got {type(sigma).__name__}"
            ) from exc
        if s.shape != (1, 1):
            raise ParameterError(f"{what}: sigma must be a scalar expression, got shape {s.shape}")
        free = [str(v) for v in ca.symvar(s) if not ca.depends_on(v, self.x)]
        if free:
            raise ParameterError(
                f"{what}: sigma depends on symbols not in x: {', '.join(free)}"
            )
        self.sigma = s
        self.hessian, self.grad = ca.hessian(s, self.x)
        self.constant = not ca.depends_on(s, self.x)
        self.xdot = ca.SX.sym(f"{self.name}_xdot", self.x.size1())
        self.phi = self.phi_of(self.xdot)

    @property
    def n(self) -> int:
        """Dimension of x."""
        return self.x.size1()

    def phi_of(self, xdot: ca.SX) -> ca.SX:
        """φ = σ + K ∇σᵀ ẋ for a given ẋ expression (eqs 17, 25)."""
        return self.sigma + self.K * ca.dot(self.grad, xdot)

    def on(self, x: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        """(σ, ∇σ, H) re-expressed on another symbol vector ``x`` of the same size."""
        if x.shape != self.x.shape:
            raise ParameterError(
                f"Constraint {self.name!r}: x has shape {x.shape}, the constraint's {self.x.shape}"
            )
        exprs = ca.substitute([self.sigma, self.grad, self.hessian], [self.x], [x])
        return exprs[0], exprs[1], exprs[2]

    def __repr__(self) -> str:
        return f"Constraint({self.name!r}, sigma={self.sigma}, K={self.K:g})"


class ConstraintValues(tuple):
    """``(sigma, grad, phi, active, k)`` returned by `ConstraintSet.evaluate`.

    All arrays are the set's buffers, overwritten by the next call: copy what you keep.
    ``grad`` is n x N (column i = ∇σ_i), ``active`` a bool mask (φ_i ≥ 0), ``k`` =
    Σ_active ∇σ_i (pseudo-code line 3).
    """

    __slots__ = ()

    sigma = property(lambda self: self[0])
    grad = property(lambda self: self[1])
    phi = property(lambda self: self[2])
    active = property(lambda self: self[3])
    k = property(lambda self: self[4])


class ConstraintSet:
    """N constraints on one symbol vector x, compiled for cheap per-tick evaluation.

    Parameters
    ----------
    constraints : sequence of Constraint
        Distinct names, each on a symbol vector of the size of ``x`` (a constraint written on
        other symbols is re-expressed on ``x``).
    x : casadi.SX
        The symbol vector (p for the PCA, q for the RRS).
    name : str
        Name of the compiled functions and of error messages.

    Attributes
    ----------
    names : tuple of str
    K : ndarray (N,)
        Approaching parameters.
    constant : tuple of str
        Names of constraints that do not depend on x (see the module docstring).
    n, N : int
        Dimension of x, number of constraints.
    sigma_sx, grad_sx, hessians_sx : casadi.SX
        σ (N x 1), the gradients (n x N) and the Hessians (tuple of n x n) on ``x``, to build
        further compiled functions from (as `bounds.PCBoundCheck` does).

    Raises
    ------
    ParameterError
        Empty set, duplicate names, a size mismatch, or a constant constraint that is violated.

    Examples
    --------
    User constraints come for free: write σ in CasADi, get ∇σ, H and φ. Stay out of a
    sphere of radius 0.1 around c, and out of a vertical column (cylinder of radius 0.05 around
    the axis x = 0.6, y = 0):

    >>> p = ca.SX.sym("p", 3)
    >>> c = ca.DM([0.5, 0.0, 0.2])
    >>> sphere = Constraint("sphere", 0.1**2 - ca.sumsqr(p - c), p, K=0.03)
    >>> column = Constraint("column", 0.05**2 - (p[0] - 0.6)**2 - p[1]**2, p, K=0.03)
    >>> cs = ConstraintSet([sphere, column], p)
    >>> sigma, grad, phi, active, k = cs.evaluate([0.5, 0.0, 0.15], [0.0, 0.0, 1.0])
    >>> sigma.round(4).tolist(), grad[:, 0].round(4).tolist()
    ([0.0075, -0.0075], [-0.0, -0.0, 0.1])
    >>> phi.round(4).tolist(), cs.active_names(active)
    ([0.0105, -0.0075], ('sphere',))
    >>> cs.hessians([0.5, 0.0, 0.15])[0].tolist()
    [[-2.0, 0.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, -2.0]]
    """

    def __init__(
        self, constraints: Sequence[Constraint], x: ca.SX, name: str = "constraints"
    ) -> None:
        self.name = str(name)
        what = f"ConstraintSet {self.name!r}"
        self.x = _as_symbol_vector(x, what)
        cons = tuple(constraints)
        if not cons:
            raise ParameterError(f"{what}: needs at least one constraint")
        for c in cons:
            if not isinstance(c, Constraint):
                raise ParameterError(f"{what}: expected Constraint objects, got {type(c).__name__}")
        names = [c.name for c in cons]
        dup = sorted({nm for nm in names if names.count(nm) > 1})
        if dup:
            raise ParameterError(f"{what}: duplicate constraint names {dup}")
        n = self.x.size1()
        for c in cons:
            if c.n != n:
                raise ParameterError(
                    f"{what}: constraint {c.name!r} is on {c.n} variables, the set's x has {n}"
                )
        self.constraints = cons
        self.names = tuple(names)
        self._names_arr = np.array(self.names, dtype=object)
        self.n, self.N = n, len(cons)
        self.K = np.array([c.K for c in cons])
        self.constant = tuple(c.name for c in cons if c.constant)

        xdot = ca.SX.sym("xdot", n)
        sig, grads, hess = [], [], []
        for c in cons:
            s, g, h = c.on(self.x)
            sig.append(s)
            grads.append(g)
            hess.append(h)
        sigma = ca.vertcat(*sig)
        grad = ca.horzcat(*grads)
        self.sigma_sx, self.grad_sx, self.hessians_sx = sigma, grad, tuple(hess)
        for c, s in zip(cons, sig, strict=True):
            if c.constant:
                val = float(ca.evalf(s))
                if val >= 0:
                    raise ParameterError(
                        f"{what}: constraint {c.name!r} does not depend on x and is violated "
                        f"(sigma = {val:g} >= 0): no motion can satisfy it"
                    )
        phi = self.phi_sx(xdot)
        active = phi >= 0
        k = ca.mtimes(grad, active)
        self._eval = CompiledFunction(
            ca.Function(
                f"{self.name}_eval",
                [self.x, xdot],
                [sigma, grad, phi, active, k],
                ["x", "xdot"],
                ["sigma", "grad", "phi", "active", "k"],
            )
        )
        g = self._eval.res[1]
        self._grad_view = g if g.ndim == 2 else g.reshape((n, self.N), order="F")
        self._hess = CompiledFunction(
            ca.Function(
                f"{self.name}_hess", [self.x], [ca.vertcat(*[ca.vec(h) for h in hess])], ["x"],
                ["H"],
            )
        )
        # (n*n*N,) column-major stack -> (N, n, n); Hessians are symmetric but keep (i, r, c).
        self._hess_view = self._hess.res[0].reshape(self.N, n, n).transpose(0, 2, 1)
        v = ca.SX.sym("v", n)
        curv = ca.vertcat(*[ca.bilin(h, v, v) for h in hess])
        self._curv = CompiledFunction(
            ca.Function(f"{self.name}_curv", [self.x, v], [curv], ["x", "v"], ["vHv"])
        )
        self._sigma_fn = CompiledFunction(ca.Function(f"{self.name}_sigma", [self.x], [sigma]))
        self._bool = np.zeros(self.N, dtype=bool)

    # ---------------------------------------------------------------- per-tick evaluation
    def phi_sx(self, xdot: ca.SX) -> ca.SX:
        """φ_i = σ_i + K_i ∇σ_iᵀ ẋ for every constraint, eqs (17) and (25), as SX of x, ẋ.

        The one place the modified constraint functions are written; the switching laws'
        evaluation and the u+ bound checks (`blocks.constraints.bounds`) build on it.
        """
        return self.sigma_sx + ca.DM(self.K) * ca.mtimes(self.grad_sx.T, xdot)

    def evaluate(self, x: np.ndarray | Sequence[float], xdot: np.ndarray | Sequence[float]
                 ) -> ConstraintValues:
        """σ, ∇σ, φ, the active mask and k at (x, ẋ) in one compiled call.

        Parameters
        ----------
        x, xdot : array_like (n,)
            The point and its rate (p*_ref, ṗ*_ref for the PCA; q, q̇ for the RRS).

        Returns
        -------
        ConstraintValues
            ``(sigma (N,), grad (n, N), phi (N,), active (N,) bool, k (n,))``. The active
            set is φ_i ≥ 0, the switching condition of eqs (20) and (28) and line 3 of the
            pseudo-code; k = Σ_active ∇σ_i. Buffers are overwritten by the next call.
        """
        f = self._eval
        f.args[0][...] = x
        f.args[1][...] = xdot
        f.trigger()
        res = f.res
        act = self._bool
        np.greater(res[3], 0.5, out=act)
        return ConstraintValues((res[0], self._grad_view, res[2], act, res[4]))

    __call__ = evaluate

    def symbolic_evaluate(self, x: Any, xdot: Any) -> tuple[Any, ...]:
        """`evaluate`'s CasADi expressions of symbolic ``x``, ``xdot`` (σ, ∇σ, φ, active, k),
        from the same compiled function: the switching laws' symbolic forms call this."""
        return self._eval(x, xdot)

    def sigma(self, x: np.ndarray | Sequence[float]) -> np.ndarray:
        """σ_i(x) for all constraints (a buffer, overwritten by the next call)."""
        return self._sigma_fn(x)

    def active(self, phi: np.ndarray) -> np.ndarray:
        """The active mask φ_i ≥ 0 (eqs 20, 28) for given φ values (a new bool array)."""
        phi = np.asarray(phi, dtype=float)
        if phi.shape != (self.N,):
            raise ValueError(f"ConstraintSet {self.name!r}: phi must have shape ({self.N},)")
        return phi >= 0

    def active_names(self, mask: np.ndarray) -> tuple[str, ...]:
        """Names of the constraints selected by a bool mask (e.g. ``evaluate(...).active``)."""
        return tuple(self._names_arr[np.asarray(mask, dtype=bool)])

    def hessians(self, x: np.ndarray | Sequence[float]) -> np.ndarray:
        """All Hessians H_i(x), shape (N, n, n) (a view of the buffer, overwritten per call)."""
        self._hess(x)
        return self._hess_view

    def curvature(self, x: np.ndarray | Sequence[float], v: np.ndarray | Sequence[float]
                  ) -> np.ndarray:
        """vᵀ H_i(x) v for all constraints, shape (N,) — the Hessian terms of eqs (23), (31)."""
        return self._curv(x, v)

    def index(self, name: str) -> int:
        """Position of a constraint by name."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"ConstraintSet {self.name!r} has no constraint {name!r}") from None

    def __len__(self) -> int:
        return self.N

    def __repr__(self) -> str:
        return f"<ConstraintSet {self.name!r}: {self.N} constraints on R^{self.n}: " + (
            ", ".join(self.names) + ">"
        )
