"""The project's PUMA-560 FMU as the robot block of the Fig. 1 loop.

`puma_fmu_block` builds the FMU once into a cache folder (``$SMCOSIM_CACHE`` or
``~/.cache/smcosim``; the file name carries a hash of the model's options, so a changed model
is rebuilt) and loads it in model exchange: its states join the simulator's RK4 exactly like
the native `blocks.robot.RobotPlant`, so swapping one for the other gives the same trajectories
to rounding.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any

import numpy as np

from blocks.compiled import cache_dir

from .block import FMUBlock
from .build import build_puma_fmu

__all__ = ["puma_fmu_block", "cached_puma_fmu"]


def cached_puma_fmu(friction: bool = True, motor_inertia: bool = True) -> Path:
    """Path of the PUMA-560 FMU for these options, building it if it is not cached."""
    src = (Path(__file__).parent / "c" / "smc_fmi2_plant.c").read_bytes()
    key = hashlib.sha256(src + repr((friction, motor_inertia)).encode()).hexdigest()[:12]
    folder = cache_dir()
    path = folder / f"puma560_{key}.fmu"
    if not path.exists():
        part = folder / f"puma560_{key}.{os.getpid()}.fmu"
        build_puma_fmu(part, friction=friction, motor_inertia=motor_inertia)
        os.replace(part, path)
    return path


def puma_fmu_block(q0: Any, qd0: Any = None, mode: str = "me", period: Any = None,
                   friction: bool = True, motor_inertia: bool = True) -> FMUBlock:
    """The PUMA-560 FMU as a plant block: input ``tau`` (6), outputs ``q``, ``qd`` (6).

    Parameters
    ----------
    q0, qd0 : array_like (6,)
        Initial joint positions and speeds.
    mode : {"me", "cs"}
        Model exchange (default: integrated by the simulator, same as the native plant) or
        co-simulation (then ``period`` is required; τ is held over each step).
    """
    start = {"q0": np.asarray(q0, float)}
    if qd0 is not None:
        start["qd0"] = np.asarray(qd0, float)
    return FMUBlock(cached_puma_fmu(friction, motor_inertia), mode=mode, period=period,
                    parameters=start)
