"""Named fluids that fill an actuator's lens: density and viscosity, with their sources.

A design file names one with ``[fluid] fluid = "silicone-grease"`` (its density and
viscosity are then taken from here unless ``density`` or ``viscosity`` are given beside
it); ``hcde materials`` lists them. Each :class:`Fluid` says where its numbers come from
and what could not be checked.

How far the numbers go:

* **Water** at 20 C: 998.2 kg/m^3 and 1.002 mPa s are the standard values (the NBS
  datum 1002.0 uPa s of Kestin, Sokolov & Wakeham, J. Phys. Chem. Ref. Data 7, 941
  (1978); the IAPWS 2008 formulation, Huber et al., J. Phys. Chem. Ref. Data 38, 101
  (2009), agrees within its uncertainty).
* **Silicone oils** (PDMS, Dow Corning 200 / XIAMETER PMX-200 grades): the grade is the
  kinematic viscosity at 25 C in cSt, so the dynamic viscosity is grade x density. The
  100 cSt grade's specific gravity 0.964 was read in a secondary source quoting the
  PMX-200 data sheet; the grades 1000 and 10 000 cSt take 0.970, the upper end of the
  0.87-0.97 range of the 200-fluid family, which was not verified for those grades.
* **Silicone grease** (the fluid of the Carpi, Frediani & De Rossi prototype, MRS Proc.
  2011): PDMS oil thickened with fumed silica. Neither its grade nor its density nor its
  viscosity could be verified from a primary source. A grease is a yield-stress,
  shear-thinning fluid: its apparent viscosity falls by orders of magnitude with the
  shear rate and must be given at a shear rate and a temperature. The value taken,
  100 Pa s, is the low end of the apparent low-shear range usually quoted for silicone
  greases (100 to 1000+ Pa s, not verified); the low end because the lens is sheared well
  above the low-shear plateau when it moves at tens to hundreds of hertz. The density
  1000 kg/m^3 is an estimate: PDMS (965 kg/m^3) with a few to 10 wt% of fumed silica
  (2200 kg/m^3) gives 980 to 1030 kg/m^3 by the rule of mixtures. hcde treats the
  grease as a Newtonian fluid of that viscosity; the damping it predicts scales with the
  viscosity in creeping flow, so a user with a measured value should give it
  (``viscosity = "..."``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hcde.errors import ConfigError


@dataclass(frozen=True)
class Fluid:
    """A Newtonian fluid for the lens (SI), checked when built.

    Parameters
    ----------
    name : str
        Registry key.
    density : float
        rho [kg/m^3], >= 0.
    viscosity : float
        eta [Pa s], >= 0.
    source : str
        Where the numbers come from.
    conditions : str
        Temperature, shear rate, grade.
    verification : str
        What was checked, and what could not be.
    newtonian : bool
        False for a shear-thinning fluid represented by one apparent viscosity.
    """

    name: str
    density: float  #: [kg/m^3]
    viscosity: float  #: [Pa s]
    source: str
    conditions: str
    verification: str
    newtonian: bool = True

    def __post_init__(self):
        for key, unit in (("density", "kg/m^3"), ("viscosity", "Pa s")):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise ConfigError(f"fluid {self.name!r} {key} must be a finite number >= 0 "
                                  f"[{unit}], got {v!r}")
            object.__setattr__(self, key, float(v))

    def describe(self) -> dict:
        """The fluid as a JSON-ready dict (SI)."""
        return {"name": self.name, "density": self.density, "viscosity": self.viscosity,
                "newtonian": self.newtonian, "source": self.source,
                "conditions": self.conditions, "verification": self.verification}


_PMX = ("XIAMETER PMX-200 (Dow Corning 200) silicone fluid data; specific gravity of the "
        "100 cSt grade as quoted from the PMX-200 page (cosmeticsandtoiletries.com)")


def _silicone_oil(cst: int, sg: float, verified: bool) -> Fluid:
    return Fluid(
        name=f"silicone-oil-{cst}cst", density=1000.0 * sg, viscosity=cst * 1e-6 * 1000.0 * sg,
        source=_PMX, conditions=f"{cst} cSt grade at 25 C; eta = nu x rho",
        verification=("specific gravity 0.964 read in a secondary source quoting the data "
                      "sheet" if verified else
                      "specific gravity 0.970 assumed (the 0.87-0.97 range of the 200 fluids, "
                      "secondary source); not verified for this grade"))


#: the named fluids, by name (see the module docstring for what each value rests on)
FLUIDS: dict[str, Fluid] = {
    "water": Fluid(
        name="water", density=998.2, viscosity=1.002e-3,
        source=("J. Kestin, M. Sokolov, W. A. Wakeham, J. Phys. Chem. Ref. Data 7, 941 (1978) "
                "(NBS datum 1002.0 uPa s at 20 C); IAPWS 2008 viscosity formulation, "
                "M. L. Huber et al., J. Phys. Chem. Ref. Data 38, 101 (2009); density from "
                "the IAPWS-based tables"),
        conditions="20 C, 0.1 MPa",
        verification=("the NBS datum read in its abstract; 998.2 kg/m^3 read in a table citing "
                      "IAPWS and CRC; the IAPWS point value itself not read")),
    "silicone-oil-100cst": _silicone_oil(100, 0.964, True),
    "silicone-oil-1000cst": _silicone_oil(1000, 0.970, False),
    "silicone-oil-10000cst": _silicone_oil(10000, 0.970, False),
    "silicone-grease": Fluid(
        name="silicone-grease", density=1000.0, viscosity=100.0, newtonian=False,
        source=("the fluid of F. Carpi, G. Frediani, D. De Rossi, Hydrostatically coupled "
                "dielectric elastomer actuators: new opportunities for haptics, MRS Online "
                "Proceedings Library (Cambridge University Press, online 28 March 2011); "
                "no grade, density or viscosity given there"),
        conditions=("shear-thinning, yield-stress fluid (PDMS oil with fumed silica): 100 Pa s "
                    "is an apparent viscosity, the low end of the 100 to 1000+ Pa s usually "
                    "quoted at low shear, taken low because the lens shears it well above "
                    "the low-shear plateau; density estimated by the rule of mixtures"),
        verification=("NOT verified: no primary source for a silicone grease's density or "
                      "viscosity could be read; both values are estimates, and the damping "
                      "hcde predicts with it scales with the viscosity")),
}


def fluid(name) -> Fluid:
    """The named fluid ``name`` (case and surrounding spaces ignored).

    Raises
    ------
    hcde.errors.ConfigError
        If the name is unknown (one line listing the known names).
    """
    key = name.strip().lower() if isinstance(name, str) else None
    if key not in FLUIDS:
        raise ConfigError(f"fluid: unknown fluid {name!r}; known: {', '.join(FLUIDS)}")
    return FLUIDS[key]


__all__ = ["FLUIDS", "Fluid", "fluid"]
