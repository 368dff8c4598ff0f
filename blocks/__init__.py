"""Typed blocks: the framework's Block and port types, the generic library, and (in the
sub-packages) the PUMA-560 model, the constraints and every box of the paper's Fig. 1."""

from .arithmetic import Gain, Product, Relay, Saturation, Sum
from .continuous import ODE, StateSpace
from .core import Block, Input, Output, ParameterError, PeriodError, as_period
from .discrete import (
    ButterworthLowPass2,
    DiscreteDerivative,
    DiscreteIntegrator,
    DiscreteLTI,
    FirstOrderLowPass,
    UnitDelay,
    ZeroOrderHold,
)
from .function import FunctionBlock
from .sources import Constant, TimeFunction

__all__ = [
    "Block", "Input", "Output", "ParameterError", "PeriodError", "as_period",
    "Constant", "TimeFunction", "Gain", "Sum", "Product", "Saturation", "Relay",
    "DiscreteIntegrator", "DiscreteDerivative", "ZeroOrderHold", "UnitDelay", "DiscreteLTI",
    "FirstOrderLowPass", "ButterworthLowPass2", "StateSpace", "ODE", "FunctionBlock",
]
