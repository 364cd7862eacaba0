"""Stretch energies of incompressible membranes and the ideal-dielectric term.

A material is a frozen dataclass that knows its stretch energy W_s(l1, l2),
normalised by the small-strain shear modulus mu, through four derivatives
(dW/dl1, dW/dl2, d2W/dl1^2, d2W/dl1dl2). Under voltage control the ideal
dielectric adds -(e^2/2) l1^2 l2^2 to the energy (e = Phi/H / sqrt(mu/eps)).

Built-in materials are evaluated inside one compiled kernel (dispatch on an
integer code); a user material brings a numba-compiled derivative function
(see :class:`CustomMaterial`).
"""

from hcde.materials.electro import nominal_stresses, stress_derivatives, true_field, true_stresses
from hcde.materials.laws import (
    MATERIALS,
    CustomMaterial,
    Gent,
    Material,
    MooneyRivlin,
    NeoHookean,
    Ogden,
    Yeoh,
    make_material,
)

__all__ = [
    "MATERIALS",
    "CustomMaterial",
    "Gent",
    "Material",
    "MooneyRivlin",
    "NeoHookean",
    "Ogden",
    "Yeoh",
    "make_material",
    "nominal_stresses",
    "stress_derivatives",
    "true_field",
    "true_stresses",
]
