"""hcde: computational model of hydrostatically coupled dielectric elastomer actuators.

Two prestretched elastomer membranes clamped on rings share a sealed,
incompressible fluid; a voltage on the bottom (active) membrane pulls the top
(passive) one down, and a flat punch pressed on the top one meets a blocking
force. The model is that of Wang, Cai, Carpi and Suo (J. Appl. Mech. 79,
031008, 2012), generalised to any hyperelastic law and dissimilar membranes.

>>> from hcde import Actuator, table1_design
>>> act = Actuator(table1_design())
>>> act.solve(voltage=2500.0).apical_displacement   # [m]
"""

# first: where numba caches, set before any compiled function is defined (see hcde.jit)
from hcde import jit  # noqa: F401

# isort: split
from hcde import deprecated
from hcde.actuator import Actuator
from hcde.design import ActuatorDesign, MembraneDesign, table1_design
from hcde.errors import (
    ConfigError,
    FoldPassed,
    HCDEError,
    LossOfTension,
    MaterialInstability,
    NoEquilibrium,
    NotConverged,
    SolverError,
    StretchLimit,
)
from hcde.materials import CustomMaterial, Gent, MooneyRivlin, NeoHookean, Ogden
from hcde.membrane.model import Membrane
from hcde.results import Fold, Path, State

__version__ = "0.1.0"

# the module names of earlier releases import, with a DeprecationWarning
deprecated.install()

__all__ = [
    "Actuator",
    "ActuatorDesign",
    "ConfigError",
    "CustomMaterial",
    "FoldPassed",
    "Fold",
    "Gent",
    "HCDEError",
    "LossOfTension",
    "MaterialInstability",
    "Membrane",
    "MembraneDesign",
    "MooneyRivlin",
    "NeoHookean",
    "NoEquilibrium",
    "NotConverged",
    "Ogden",
    "Path",
    "SolverError",
    "State",
    "StretchLimit",
    "table1_design",
]
