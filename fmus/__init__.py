"""FMU plants: run FMUs (FMI 2.0 / 3.0) as diagram blocks, and build a robot's plant FMU.

- `FMUBlock` (`fmus.block`, the factory beside the two classes it makes; their shared base
  `fmus.block_base.FMUBlockBase`): an FMU as a block, co-simulation (`fmus.cosim`: discrete, one
  doStep per firing) or model exchange (`fmus.modelex`: continuous, the simulator integrates
  its derivatives and handles its state, time and step events), driven by fmpy's low-level
  classes; ports of every numeric variable type (`fmus.ports`).
- `build_chain_fmu` (`fmus.build`): the plant FMU of any `blocks.robot.SerialChain`, built on
  this machine from the project's CasADi model (generated C + the project's FMI 2.0 wrapper
  in ``fmus/c``); `fmus.plant.plant_fmu_block` caches it and loads it as a block.
- `fmus.errors`: the exceptions, all subclasses of `FMUError` (a `ValueError`).
"""

from . import errors
from .block import FMUBlock
from .block_base import FMUBlockBase
from .build import build_chain_fmu, build_plant_fmu
from .build_command import main_build_fmu
from .cosim import FMUCoSimulationBlock
from .errors import *  # noqa: F403  (the exceptions, listed in errors.__all__)
from .modelex import FMUModelExchangeBlock

__all__ = [
    "FMUBlock",
    "FMUBlockBase",
    "FMUCoSimulationBlock",
    "FMUModelExchangeBlock",
    "build_plant_fmu",
    "build_chain_fmu",
    "main_build_fmu",
    *errors.__all__,
]
