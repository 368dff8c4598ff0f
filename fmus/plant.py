"""A robot's plant FMU as the robot block of the Fig. 1 loop, for any `SerialChain`.

`plant_fmu_block` builds the chain's forward-dynamics FMU once into the cache folder
(``$SMCOSIM_CACHE`` or ``~/.cache/smcosim``; the file name carries a hash of everything the
FMU depends on, `plant_fmu_key`, so a changed model is rebuilt, and the entry is verified
against a checksum sidecar before use) and loads it in
model exchange: its states join the simulator's RK4 exactly like the native
`blocks.robot.RobotPlant`, so swapping one for the other gives the same trajectories to
rounding.
"""

from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from blocks.cache import fetch, key_of
from blocks.compiled import cache_dir
from blocks.robot import SerialChain

from .block import FMUBlock
from .block_base import FMUBlockBase
from .build import (
    FMU_CFLAGS,
    build_chain_fmu,
    compiler_path,
    fd_c_source,
    fmpy_include_dir,
    wrapper_text,
)
from .errors import FMUBuildError
from .friction import chain_dynamics

__all__ = ["plant_fmu_block", "cached_plant_fmu", "plant_fmu_key"]


def compiler_identity(cc: str | None = None) -> tuple[str, str]:
    """The C compiler a build would use and its ``--version`` text (for cache keys)."""
    path = compiler_path(cc)
    try:
        out = subprocess.run([path, "--version"], capture_output=True, text=True, timeout=30,
                             check=False).stdout
    except (OSError, subprocess.SubprocessError) as exc:
        raise FMUBuildError(f"C compiler {path!r} does not run: {exc}") from exc
    return path, out.strip()


def plant_fmu_key(chain: SerialChain, friction: bool | None = None,
                  motor_inertia: bool | None = None,
                  coulomb_smoothing: float | None = None) -> tuple[str, dict]:
    """The cache key of a plant FMU and what it hashes.

    The key covers everything the built FMU depends on: the C that CasADi generates for the
    chain's forward dynamics (so any change of the DH table, masses, friction, flags), the
    project's C wrapper, the FMI headers compiled against, the CasADi version, the C
    compiler's path and ``--version`` text, and the compiler flags.
    """
    fd = chain_dynamics(chain, friction, motor_inertia, coulomb_smoothing)
    cc, cc_version = compiler_identity()
    headers = (fmpy_include_dir() / "fmi2Functions.h").read_bytes()
    parts = {"fd_c": fd_c_source(fd), "wrapper": wrapper_text(),
             "casadi": ca.__version__, "cc": cc, "cc_version": cc_version,
             "cflags": " ".join(FMU_CFLAGS), "name": chain.name}
    key = key_of(*parts.values(), headers)
    meta = {k: v for k, v in parts.items() if k not in ("fd_c", "wrapper")}
    return key, meta


def cached_plant_fmu(chain: SerialChain, friction: bool | None = None,
                     motor_inertia: bool | None = None,
                     coulomb_smoothing: float | None = None) -> Path:
    """Path of the plant FMU of ``chain`` with these dynamics flags, built if not cached.

    The entry is verified against its checksum sidecar before use (`blocks.cache.fetch`): a
    truncated or corrupted FMU is removed and rebuilt with a `CacheEntryWarning`.

    Parameters
    ----------
    chain : blocks.robot.SerialChain
        The robot.
    friction, motor_inertia : bool, optional
        Override the chain's dynamics flags.
    coulomb_smoothing : float, optional
        Another smoothing speed ε of the Coulomb friction than the chain's (`fmus.friction`).
    """
    key, meta = plant_fmu_key(chain, friction, motor_inertia, coulomb_smoothing)
    path = cache_dir() / f"{chain.name}_{key}.fmu"
    return fetch(path, lambda part: build_chain_fmu(
        part, chain, friction=friction, motor_inertia=motor_inertia,
        coulomb_smoothing=coulomb_smoothing), meta, what=f"plant FMU of {chain.name!r}")


def plant_fmu_block(chain: SerialChain, q0: Any, qd0: Any = None, mode: str = "me",
                    period: Any = None, friction: bool | None = None,
                    motor_inertia: bool | None = None,
                    coulomb_smoothing: float | None = None) -> FMUBlockBase:
    """The plant FMU of ``chain`` as a block: input ``tau`` (n), outputs ``q``, ``qd`` (n).

    Parameters
    ----------
    chain : blocks.robot.SerialChain
        The robot (n joints).
    q0, qd0 : array_like (n,)
        Initial joint positions and speeds.
    mode : {"me", "cs"}
        Model exchange (default: integrated by the simulator, same as the native plant) or
        co-simulation (then ``period`` is required; τ is held over each step).
    friction, motor_inertia : bool, optional
        Override the chain's dynamics flags.
    coulomb_smoothing : float, optional
        Another smoothing speed ε of the Coulomb friction than the chain's (`fmus.friction`).
    """
    start = {"q0": np.asarray(q0, float)}
    if qd0 is not None:
        start["qd0"] = np.asarray(qd0, float)
    return FMUBlock(cached_plant_fmu(chain, friction, motor_inertia, coulomb_smoothing),
                    mode=mode, period=period, parameters=start)
