"""Named inputs and named states: tuples whose fields a block reads by name.

A block's inputs reach ``output``, ``update`` and ``derivative`` as one tuple in declared port
order; that tuple is an instance of a class generated from the declared ports, so the block
reads ``u.q`` and ``u.B`` (and ``u[2]`` still works: it is a tuple). The class is made once
per block class (`input_type`); a block whose port names the instance chooses (`Sum`'s
``u1, u2, ...``, an FMU's variables) gets one per distinct list of names.

A state of several parts is declared with `State`, as a class attribute::

    class PID(Block):
        X = State("i", "e_prev", "d_prev")

        def initial_state(self):
            return self.X(self.x0, np.zeros(self.n), np.zeros(self.n))

The numeric methods receive and return such tuples. The symbolic methods receive the same
tuple, of CasADi expressions of the same shapes, and may return one: the framework flattens
it part after part (each part row by row), which is the layout of `Block.symbolic_state`
too, so both paths share one layout (`flatten_state`, `unflatten_state`).
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np

__all__ = ["State", "input_type", "is_state_type", "flatten_state", "unflatten_state",
           "shaped_port", "as_named_state"]

_FAMILY_TYPES: dict[tuple[type, tuple[str, ...]], type] = {}


def State(*fields: str) -> type:  # noqa: N802 - a class factory, used like a class
    """A named-state class with these fields, declared as a class attribute of a block.

    Returns
    -------
    type
        A `collections.namedtuple` class; the block builds its states with it
        (``self.X(i, e_prev, d_prev)``) and reads them by name (``x.i``).

    Raises
    ------
    ValueError
        For a field that is not a Python identifier, or repeated.
    """
    cls = namedtuple("State", fields)
    cls._is_block_state = True  # what Block.__init_subclass__ looks for
    return cls


def is_state_type(value: Any) -> bool:
    """True for a class made by `State`."""
    return isinstance(value, type) and getattr(value, "_is_block_state", False) is True


def make_input_type(owner: type, names: tuple[str, ...]) -> type:
    """The named-tuple class of a block class's inputs ``names`` (names that are not Python
    identifiers, an FMU's ``der(x)``, are reachable by position only)."""
    cls = namedtuple(f"{owner.__name__}Inputs", names, rename=True)
    cls.__module__ = owner.__module__
    cls.__qualname__ = f"{owner.__qualname__}.declared_input_type"  # picklable by this name
    return cls


def input_type(block: Any) -> type:
    """The named-tuple class of ``block``'s inputs: its class's own when the ports are the
    declared ones, else one per distinct list of port names (made once, then cached)."""
    names = tuple(p.name for p in block.inputs)
    own = type(block).declared_input_type
    if own is not None and own._fields == names:
        return own
    key = (type(block), names)
    cls = _FAMILY_TYPES.get(key)
    if cls is None:
        cls = _FAMILY_TYPES[key] = namedtuple(f"{type(block).__name__}Inputs", names,
                                              rename=True)
    return cls


def shaped_port(sym: Any, shape: tuple[int, ...]) -> Any:
    """A port's symbol (a flat column, row by row) as the matrix it is, for a 2-D port."""
    if len(shape) != 2:
        return sym
    import casadi as ca

    return ca.reshape(sym, shape[1], shape[0]).T


def flatten_state(x: Any) -> Any:
    """A named state (numeric) as one flat float vector, part after part, each row by row."""
    return np.concatenate([np.asarray(v, dtype=float).ravel() for v in x]) if len(x) else \
        np.zeros(0)


def unflatten_state(state_type: type, shapes: list[tuple[int, ...]], flat: Any) -> Any:
    """The flat symbolic state ``flat`` as a named state of parts of these ``shapes``."""
    parts = []
    at = 0
    for shape in shapes:
        n = int(np.prod(shape)) if shape else 1
        parts.append(shaped_port(flat[at:at + n], shape))
        at += n
    return state_type(*parts)


def as_named_state(block: Any, x: Any) -> Any:
    """A state read back as a plain tuple (a snapshot keeps tuples, not their class) as the
    block's named state again; any other state as it is."""
    cls = block.state_type
    if cls is not None and type(x) is tuple and len(x) == len(cls._fields):
        return cls(*x)
    return x
