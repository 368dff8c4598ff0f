"""The generic block library: sources, arithmetic, nonlinear, continuous and discrete blocks,
routing, lookup, the PID and the scope.

Every block here is also importable from `blocks` (``from blocks import Gain``). Nothing here
knows of robots, constraints or the paper's scheme. docs/blocks.md lists them all.
"""

from .arithmetic import Gain, Product, Sum
from .continuous import ODE, StateSpace
from .filters import ButterworthLowPass2, DiscreteLTI, FirstOrderLowPass
from .function import FunctionBlock
from .hybrid import BouncingBall, HysteresisRelay
from .integrators import DiscreteDerivative, DiscreteIntegrator
from .lookup import LookupRangeError, LookupTable
from .nonlinear import DeadZone, Relay, Saturation
from .pid import PID
from .rate_limiter import RateLimiter
from .routing import Demux, Mux, Selector
from .sampling import NoisyZeroOrderHold, TransportDelay, UnitDelay, ZeroOrderHold
from .scope import Scope, scope_log
from .sources import Constant, TimeFunction

#: The library blocks with no symbolic form, and why: the compiled mode refuses them by name
#: (`blocks.core.NotTraceableError`; docs/compiled.md, "What does not fuse"). Every other
#: library block fuses (tests/test_block_convention.py checks both halves).
INTERPRETED_ONLY = {
    "BouncingBall": "its impacts are state events, located between ticks by the interpreted "
                    "simulator's zero-crossing search",
    "HysteresisRelay": "its switchings are state events, located between ticks by the "
                       "interpreted simulator's zero-crossing search",
}

__all__ = [
    "Constant", "TimeFunction", "Gain", "Sum", "Product", "Saturation", "Relay", "DeadZone",
    "DiscreteIntegrator", "DiscreteDerivative", "ZeroOrderHold", "UnitDelay", "TransportDelay",
    "NoisyZeroOrderHold",
    "RateLimiter", "DiscreteLTI", "FirstOrderLowPass", "ButterworthLowPass2", "PID",
    "StateSpace", "ODE", "FunctionBlock", "Mux", "Demux", "Selector", "LookupTable",
    "LookupRangeError", "Scope", "scope_log", "BouncingBall", "HysteresisRelay",
]
