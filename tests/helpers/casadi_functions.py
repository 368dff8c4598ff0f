"""A CasADi function big enough to be compiled (`blocks.compiled`), and a point to evaluate
it at; importable by a fresh process (the cache-fault tests' child scripts)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from blocks import compiled

__all__ = ["X", "big_function"]


def big_function(name: str = "big_fn") -> ca.Function:
    """A function with more than `JIT_MIN_INSTRUCTIONS` instructions: y = sum of sin/cos terms."""
    x = ca.SX.sym("x", 3)
    y = x
    for k in range(60):
        y = ca.sin(y + k) * ca.cos(y * 0.5) + x
    fn = ca.Function(name, [x], [y])
    assert fn.n_instructions() >= compiled.JIT_MIN_INSTRUCTIONS
    return fn


X = np.array([0.1, -0.2, 0.3])
