"""Forced harmonic oscillator  x'' = -w^2 x + u  (pythonfmu FMI 2.0 co-simulation test FMU).

Stepped exactly for a held input u (particular solution u / w^2):
x(t+h) = xp + (x - xp) cos(w h) + v / w sin(w h),  v(t+h) = -(x - xp) w sin(w h) + v cos(w h).
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Oscillator(Fmi2Slave):
    description = "harmonic oscillator x'' = -w^2 x + u"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.w = 2.0
        self.x0 = 1.0
        self.v0 = 0.0
        self.u = 0.0
        self.x = 0.0
        self.v = 0.0
        fixed = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        self.register_variable(Real("w", **fixed))
        self.register_variable(Real("x0", **fixed))
        self.register_variable(Real("v0", **fixed))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("x", causality=Fmi2Causality.output))
        self.register_variable(Real("v", causality=Fmi2Causality.output))

    def exit_initialization_mode(self):
        self.x, self.v = self.x0, self.v0

    def do_step(self, current_time, step_size):
        w = self.w
        xp = self.u / (w * w)
        c, s = math.cos(w * step_size), math.sin(w * step_size)
        dx = self.x - xp
        self.x, self.v = xp + dx * c + self.v / w * s, -dx * w * s + self.v * c
        return True
