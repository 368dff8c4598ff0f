"""Robot models in CasADi: standard-DH chains, the PUMA-560, the spray task, robot blocks."""

from .dh import DHLink, SerialChain
from .plant import InverseDynamicsJointController, RobotPlant
from .puma560 import PUMA560_TABLE, puma560
from .redundancy import NullSpaceBasis, pseudo_inverse, svd_null_basis
from .spray_task import SprayTask, SprayTaskFunctions

__all__ = [
    "DHLink",
    "InverseDynamicsJointController",
    "NullSpaceBasis",
    "PUMA560_TABLE",
    "RobotPlant",
    "SerialChain",
    "SprayTask",
    "SprayTaskFunctions",
    "pseudo_inverse",
    "puma560",
    "svd_null_basis",
]
