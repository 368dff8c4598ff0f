"""The Section 7 loop of two FMUs (a controller side and a robot side) in libcosim, the Open
Simulation Platform's co-simulation library (`libcosimpy`): its fixed-step master steps every
slave, then passes the outputs to the connected inputs. Shared by the FMU export tests."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np


def libcosim_run(ctl_path: Path, robot_path: Path, step: float, steps: int,
                 to_ctl: Sequence[str], to_robot: Sequence[str],
                 robot_initial: Mapping[str, float] | None = None) -> np.ndarray:
    """q of the robot (``q[1]``..``q[6]``) after each of ``steps`` steps of ``step`` s.

    ``to_ctl`` / ``to_robot``: base names of the 6-vectors connected robot -> controller and
    controller -> robot (variables ``name[1]``..``name[6]`` on both sides); ``robot_initial``:
    initial values of robot variables (by full name).
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)  # its FMI library logs every call at debug level
    ex = CosimExecution.from_step_size(step_size=round(step * 1e9))
    ctl = ex.add_local_slave(CosimLocalSlave(fmu_path=str(ctl_path), instance_name="ctl"))
    rob = ex.add_local_slave(CosimLocalSlave(fmu_path=str(robot_path), instance_name="robot"))
    refs = {s: {v.name.decode(): v.reference for v in ex.slave_variables(s)} for s in (ctl, rob)}
    for name, v in (robot_initial or {}).items():
        assert ex.real_initial_value(rob, refs[rob][name], float(v))
    for i in range(1, 7):
        for name in to_ctl:
            assert ex.connect_real_variables(rob, refs[rob][f"{name}[{i}]"], ctl,
                                             refs[ctl][f"{name}[{i}]"]) == 0  # 0: connected
        for name in to_robot:
            assert ex.connect_real_variables(ctl, refs[ctl][f"{name}[{i}]"], rob,
                                             refs[rob][f"{name}[{i}]"]) == 0
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    q_refs = [refs[rob][f"q[{i}]"] for i in range(1, 7)]
    out = []
    for _ in range(steps):
        assert ex.step()
        out.append(obs.last_real_values(rob, q_refs))
    return np.array(out)
