"""A check shared by the FMU tests: the FMI 2 variable types an FMU has none of."""

from __future__ import annotations

from typing import Any

import pytest

from fmus import FMUStatusError

__all__ = ["assert_types_refused"]


def assert_types_refused(inst: Any, get_types: tuple[str, ...], set_type: str,
                         set_value: Any) -> None:
    """On the live instance ``inst`` (`fmus.instance.FMUInstance`): getting no variable of
    each of ``get_types`` passes, getting one is an error naming the call and the type, and
    so is setting one of ``set_type`` (to ``set_value``)."""
    for vtype in get_types:
        assert list(inst.get_typed(vtype, [], 0, 0.0)) == []
        with pytest.raises(FMUStatusError,
                           match=f"fmi2Get{vtype}: this FMU has no {vtype} variables"):
            inst.get_typed(vtype, [0], 1, 0.0)
    with pytest.raises(FMUStatusError,
                       match=f"fmi2Set{set_type}: this FMU has no {set_type} variables"):
        inst.set_typed(set_type, [0], [set_value], 0.0)
