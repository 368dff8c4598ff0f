"""First-order lag  tau y' = K u - y  (pythonfmu FMI 2.0 co-simulation test FMU).

Stepped exactly for a held input: y(t + h) = a y(t) + (1 - a) K u, a = exp(-h / tau), so the
step response y(t) = K u + (y0 - K u) exp(-t / tau) is reproduced to rounding at the steps.
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Lag(Fmi2Slave):
    description = "first-order lag tau y' = K u - y"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.tau = 0.5
        self.K = 1.0
        self.y0 = 0.0
        self.u = 0.0
        self.y = 0.0
        fixed = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        self.register_variable(Real("tau", **fixed))
        self.register_variable(Real("K", **fixed))
        self.register_variable(Real("y0", **fixed))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def exit_initialization_mode(self):
        self.y = self.y0

    def do_step(self, current_time, step_size):
        a = math.exp(-step_size / self.tau)
        self.y = a * self.y + (1.0 - a) * self.K * self.u
        return True
