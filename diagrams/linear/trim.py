"""`trim`: an equilibrium of a diagram, the operating point where every continuous state has
zero derivative and every discrete state is a fixed point of its update (docs/linear.md).

The unknowns are the states of the blocks chosen (all by default) and the open inputs named
``free``; the equations are the derivatives, the updates minus the states (every block
evaluated as if due at ``t``) and the output targets. A square system is solved by CasADi's
Newton ``rootfinder`` from the guess; any other, or a square one on which Newton fails, by
``nlpsol`` (IPOPT) on the sum of squared residuals, then Gauss-Newton steps. Either way the
residual is checked, and a point that does not solve the equations is an error, not a
result.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np

from ..diagram import Diagram
from ..flat import LeafPort
from .evaluate import Equations
from .linearize import prepare
from .signals import LinearizationError, OperatingPoint, element_names
from .snapshots import open_inputs, operating_point

__all__ = ["TrimError", "trim"]

#: Largest residual (any equation, absolute) a trimmed point may leave.
TRIM_TOLERANCE = 1e-9
#: Gauss-Newton steps that polish IPOPT's least-squares point (a non-square system).
GAUSS_NEWTON_STEPS = 5


class TrimError(LinearizationError):
    """`trim` found no equilibrium; the message names the equation that is not met."""


def trim(diagram: Diagram, inputs: Mapping[str, Any] | None = None,
         outputs: Mapping[str, Any] | None = None, *, free: Sequence[str] = (),
         states: Sequence[str] | None = None, guess: OperatingPoint | None = None,
         tol: float = TRIM_TOLERANCE) -> OperatingPoint:
    """An equilibrium of ``diagram`` for given inputs, or given outputs.

    Parameters
    ----------
    diagram : Diagram
    inputs : dict, optional
        Open inputs (ports nothing drives, or the top diagram's exposed inputs) -> their
        values; those in ``free`` start there and are solved for.
    outputs : dict, optional
        Output ports -> the values they must take at the equilibrium.
    free : sequence of str
        Open inputs solved for (e.g. the torque that holds a pendulum level).
    states : sequence of str, optional
        Blocks whose states are unknowns (all blocks with a state by default); the others
        keep their ``guess`` (or initial) states.
    guess : OperatingPoint, optional
        Where the search starts (its ``t`` is the time of the equilibrium).
    tol : float
        The largest residual accepted.

    Returns
    -------
    OperatingPoint
        The states of every block and the open inputs' values, ready for `linearize`.

    Raises
    ------
    TrimError
        No equilibrium found: names the equation with the largest residual.
    LinearizationError
        Bad arguments (unknown ports, blocks without a symbolic form).
    """
    inputs, outputs = dict(inputs or {}), dict(outputs or {})
    unknown = sorted(set(free) - set(inputs))
    if unknown:
        raise LinearizationError(f"trim({diagram.name!r}): free input(s) {unknown} need a "
                                 "starting value in inputs=")
    targets = list(outputs)
    flat, ins, outs, _, eqs = prepare(diagram, list(inputs), targets, False, every=True)
    start = guess or OperatingPoint()
    op = operating_point(OperatingPoint(start.t, dict(start.states), inputs), flat, eqs,
                         diagram)
    op = open_inputs(op, ins, diagram.name)
    chosen = [b for b in eqs.order if b in op.states and (states is None or b in states)]
    missing = sorted(set(states or ()) - set(op.states))
    if missing:
        raise LinearizationError(f"trim({diagram.name!r}): block(s) {missing} have no state")
    Z = {b: ca.MX.sym(f"x_{i}", op.states[b].size) for i, b in enumerate(chosen)}
    F = {n: ca.MX.sym(f"u_{i}", op.inputs[n].size) for i, n in enumerate(free)}
    X = {b: Z.get(b, ca.DM(op.states[b])) for b in op.states}
    feed = {}
    for s in ins:
        for lp in s.reads:
            if lp not in flat.drivers:
                feed[lp] = F.get(s.name, ca.DM(op.inputs[s.name]))
    vals = eqs.outputs(op.t, X, set(eqs.order), {}, {}, feed)
    rows, labels = _equations(eqs, op, X, vals, feed, chosen)
    for s in outs:
        want = np.asarray(outputs[s.name], float).ravel()
        got = vals[s.leaf] if s.kind == "output" else eqs.read(vals, s.reads[0], {}, feed,
                                                               s.size)
        if want.size != s.size:
            raise LinearizationError(f"trim({diagram.name!r}): target of {s.name!r} must have "
                                     f"{s.size} values, got {want.size}")
        rows.append(got - want)
        labels += [f"output {n}" for n in element_names(s.name, s.size)]
    z = ca.vertcat(*Z.values(), *F.values())
    g = ca.vertcat(*rows)
    z0 = np.concatenate([op.states[b] for b in chosen] + [op.inputs[n] for n in free]) \
        if z.numel() else np.zeros(0)
    sol = _solve(z, g, z0, diagram.name, tol)
    resid = np.array(ca.Function("g", [z], [g])(sol).full(), float).ravel()
    worst = int(np.argmax(np.abs(resid))) if resid.size else 0
    if resid.size and not (np.isfinite(resid).all() and abs(resid[worst]) <= tol):
        raise TrimError(f"trim({diagram.name!r}): no equilibrium found: {labels[worst]} "
                        f"stays at {resid[worst]:.3g} (tolerance {tol:g}) at the best point")
    at = 0
    new_states, new_inputs = dict(op.states), dict(op.inputs)
    for b in chosen:
        new_states[b] = sol[at:at + op.states[b].size].copy()
        at += op.states[b].size
    for n in free:
        new_inputs[n] = sol[at:at + op.inputs[n].size].copy()
        at += op.inputs[n].size
    return OperatingPoint(op.t, new_states, new_inputs)


def _equations(eqs: Equations, op: OperatingPoint, X: dict[str, Any],
               vals: dict[LeafPort, Any], feed: dict[LeafPort, Any], chosen: list[str]
               ) -> tuple[list[Any], list[str]]:
    due = set(eqs.order)
    der = eqs.derivatives(op.t, {b: X[b] for b in chosen}, vals, {}, feed)
    upd = eqs.updates(op.t, {b: X[b] for b in chosen}, due, vals, {}, feed)
    rows, labels = [], []
    for b in chosen:
        if b in der:
            rows.append(der[b])
            labels += [f"d/dt of state {n}" for n in element_names(b, op.states[b].size)]
        else:
            rows.append(upd[b] - X[b])
            labels += [f"update of state {n}" for n in element_names(b, op.states[b].size)]
    return rows, labels


def _solve(z: Any, g: Any, z0: np.ndarray, name: str, tol: float) -> np.ndarray:
    """Newton's rootfinder on a square system; when that is singular or ends off a root,
    IPOPT on the sum of squared residuals from the guess, polished by Gauss-Newton steps
    (``lstsq`` on the exact Jacobian) so that a consistent system is met to round-off."""
    if z.numel() == 0:
        return z0
    gj = ca.Function("gj", [z], [g, ca.jacobian(g, z)])
    quiet = {"show_eval_warnings": False}
    if z.numel() == g.numel():
        try:
            rf = ca.rootfinder("trim", "newton", ca.Function("g", [z], [g]),
                               {"error_on_fail": False, **quiet})
            sol = np.array(rf(z0).full(), float).ravel()
            r = np.array(gj(sol)[0].full(), float)
            if np.isfinite(r).all() and np.abs(r).max() <= tol:
                return sol
        except RuntimeError:
            pass  # a structurally singular system: its least squares say which equation fails
    try:
        solver = ca.nlpsol("trim", "ipopt", {"x": z, "f": ca.sumsqr(g)},
                           {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                            **quiet})
        sol = np.array(solver(x0=z0)["x"].full(), float).ravel()
    except RuntimeError as exc:
        raise TrimError(f"trim({name!r}): the solver failed: {exc}") from exc
    for _ in range(GAUSS_NEWTON_STEPS):
        r, J = (np.array(m.full(), float) for m in gj(sol))
        if not (np.isfinite(r).all() and np.isfinite(J).all()):
            break
        sol = sol - np.linalg.lstsq(J, r.ravel(), rcond=None)[0]
    return sol
