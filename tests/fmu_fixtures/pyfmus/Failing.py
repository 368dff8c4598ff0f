"""Integrator y' = u that raises in doStep once t + h > fail_at (pythonfmu test FMU)."""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Failing(Fmi2Slave):
    description = "integrator that fails after fail_at seconds"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fail_at = 0.25
        self.u = 0.0
        self.y = 0.0
        self.register_variable(Real("fail_at", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        if current_time + step_size > self.fail_at + 1e-12:
            raise RuntimeError(f"fixture failure: u = {self.u} at t = {current_time}")
        self.y += self.u * step_size
        return True
