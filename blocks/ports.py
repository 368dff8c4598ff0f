"""Port declarations: `Input`, `Output` and the families `Inputs`, `Outputs` (class attributes
of a block, `blocks.core.Block`), and the descriptor that expands them on an instance."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

__all__ = ["Input", "Output", "Inputs", "Outputs", "Ports"]


@dataclass(frozen=True)
class _PortSpec:
    shape: Any = 1
    doc: str = ""
    unit: str = ""
    name: str = ""

    def __set_name__(self, owner: type, name: str) -> None:
        object.__setattr__(self, "name", name)


@dataclass(frozen=True)
class Input(_PortSpec):
    """An input port declaration (a class attribute; the port's name is the attribute's).

    Parameters
    ----------
    shape : int, str or tuple
        Array shape. Strings name an attribute of the block instance (``"n"`` means
        ``(self.n,)``), so one class serves every size.
    doc, unit : str
        What the signal is, and its unit.
    """


@dataclass(frozen=True)
class Output(_PortSpec):
    """An output port declaration (a class attribute; the port's name is the attribute's).

    Parameters
    ----------
    shape : int, str or tuple
        As for `Input`.
    feedthrough : bool or str
        True if the output depends on the *current* input (direct feedthrough); a string
        names a bool attribute of the instance (a state-space block feeds through iff D ≠ 0).
        Outputs that depend only on the state (integrators, delays, plants) break loops.
    doc, unit : str
        What the signal is, and its unit.
    """

    feedthrough: bool | str = False


@dataclass(frozen=True)
class Inputs(_PortSpec):
    """A family of input ports whose names the instance chooses (a class attribute).

    Parameters
    ----------
    shape : str
        Name of an instance attribute holding a mapping ``port name -> shape`` (an int, a
        tuple or an attribute name, as for `Input`), in port order: ``Sum("+-")`` sets
        ``self.terms = {"u1": "n", "u2": "n"}`` and declares ``u = Inputs("terms")``.
    doc, unit : str
        What the signals are, and their unit (for every port of the family).
    """


@dataclass(frozen=True)
class Outputs(_PortSpec):
    """A family of output ports whose names the instance chooses; see `Inputs`.

    Parameters
    ----------
    shape : str
        Name of an instance attribute holding a mapping ``port name -> shape``.
    feedthrough : bool or str
        As for `Output`, for every port of the family.
    doc, unit : str
        As for `Inputs`.
    """

    feedthrough: bool | str = False


def _expand(block: Any, decls: tuple[_PortSpec, ...]) -> tuple[Any, ...]:
    """The instance's concrete ports: families expanded, attribute feedthrough resolved."""
    out: list[Any] = []
    for d in decls:
        if isinstance(d, (Inputs, Outputs)):
            kind = Input if isinstance(d, Inputs) else Output
            family: Mapping[str, Any] = getattr(block, d.shape)
            extra = {"feedthrough": d.feedthrough} if kind is Output else {}
            out.extend(kind(shape, doc=d.doc, unit=d.unit, name=name, **extra)
                       for name, shape in family.items())
        else:
            out.append(d)
    return tuple(replace(p, feedthrough=bool(getattr(block, p.feedthrough)))
                 if isinstance(p, Output) and isinstance(p.feedthrough, str) else p
                 for p in out)


class Ports:
    """``block.inputs`` / ``block.outputs``: on the class, the declarations; on an instance,
    the concrete ports (families expanded). A non-data descriptor: an instance that assigns
    its own tuple (the FMU block, whose ports come from a model description) overrides it."""

    def __init__(self, attr: str) -> None:
        self.attr = attr

    def __get__(self, obj: Any, owner: type) -> tuple[Any, ...]:
        decls = getattr(owner, self.attr)
        return decls if obj is None else _expand(obj, decls)
