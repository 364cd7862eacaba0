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
from hcde.lazy import lazy_names

__version__ = "0.1.0"

#: the facade's names, imported on first use (``import hcde`` costs nothing until then;
#: a command of ``hcde`` imports only what its work needs)
_LAZY = {
    "Actuator": "hcde.actuator.actuator",
    "ActuatorDesign": "hcde.design",
    "MembraneDesign": "hcde.design",
    "table1_design": "hcde.design",
    "CustomMaterial": "hcde.materials.laws",
    "Gent": "hcde.materials.laws",
    "MooneyRivlin": "hcde.materials.laws",
    "NeoHookean": "hcde.materials.laws",
    "Ogden": "hcde.materials.laws",
    "Yeoh": "hcde.materials.laws",
    "Membrane": "hcde.membrane.model",
    "Fold": "hcde.results",
    "Path": "hcde.results",
    "State": "hcde.results",
}

__all__ = [
    "Actuator",
    "ActuatorDesign",
    "ConfigError",
    "CustomMaterial",
    "Fold",
    "FoldPassed",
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
    "Yeoh",
    "table1_design",
]

# the module names of earlier releases import, with a DeprecationWarning
deprecated.install()


__getattr__, __dir__ = lazy_names(__name__, _LAZY, globals())
