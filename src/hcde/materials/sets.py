"""Named material parameter sets: published elastomer constants, by name.

A design file may name a set instead of a law (``material = "vhb4910-wang2012"``):
the set then gives the law, its constants, ``shear_modulus`` and
``relative_permittivity``; any of those keys given in the same table wins over
the set's value. :data:`MATERIAL_SETS` holds the sets, each with its source,
the conditions it was identified under, and what this project checked of it;
``hcde materials`` lists them. A set is offered only where its constants could be read
in a source that is named; :data:`DROPPED_SETS` lists the names of sets that were
offered before and why they were dropped (a design file naming one gets that reason).

The viscoelastic sets (``vhb4910-hossain2012``, ``vhb4910-wang2016``) give
their equilibrium branch as the elastic law; their viscous branches stay in
:mod:`hcde.materials.viscous_sets` (one copy of the numbers), listed by
:meth:`MaterialSet.describe`. Where design files read viscous branches, such a
name stands for the parameter set itself (:func:`expand_material_sets` with
``branches=True``), which brings the branches into the design. The parameter set's own
name (``material = "hossain2012"``) is a short name of the same set.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

from hcde.errors import ConfigError
from hcde.materials import MATERIALS, make_material
from hcde.materials.viscous_sets import parameter_set
from hcde.units import parse_quantity


@dataclass(frozen=True)
class MaterialSet:
    """One named set of elastomer constants (SI).

    Parameters
    ----------
    name : str
        Registry key, as written in a design file: ``"vhb4910-wang2012"``.
    elastomer : str
        The commercial or generic material, e.g. ``"3M VHB 4910"``.
    law : str
        hcde's law for it (``"neo-hookean"``, ``"gent"``, ...).
    constants : dict
        The law's dimensionless constants (``{"jm": 104.6}``).
    shear_modulus : float
        Small-strain shear modulus mu [Pa].
    relative_permittivity : float
        eps / eps0 [-].
    source : str
        Citation of where the numbers come from.
    conditions : str
        What the set was identified from (test, rate, temperature, prestretch).
    verification : str
        What this project checked, against what, and what it did not.
    viscoelastic : str or None
        Key of :data:`hcde.materials.viscous_sets.PARAMETER_SETS` holding the
        viscous branches of the same fit, or None for an elastic set.
    permittivity_slope : float, default 0.0
        d eps_r / d prestretch [-] of a permittivity that depends on the prestretch:
        ``eps_r = relative_permittivity + permittivity_slope * (prestretch - 1)``, with
        ``relative_permittivity`` the unstretched value. A design file that does not
        give ``relative_permittivity`` gets it at its membrane's prestretch.
    """

    name: str
    elastomer: str
    law: str
    constants: dict = field(compare=False)
    shear_modulus: float
    relative_permittivity: float
    source: str
    conditions: str
    verification: str
    viscoelastic: str | None = None
    permittivity_slope: float = 0.0

    def permittivity_at(self, prestretch: float) -> float:
        """The relative permittivity of the set at an equal-biaxial prestretch.

        Parameters
        ----------
        prestretch : float
            The equal-biaxial prestretch [-].

        Returns
        -------
        float
            eps_r [-]: ``relative_permittivity + permittivity_slope (prestretch - 1)``.
        """
        return float(self.relative_permittivity + self.permittivity_slope * (prestretch - 1.0))

    def design_entries(self) -> dict:
        """The design-file keys this set stands for.

        Returns
        -------
        dict
            ``material`` (the law's name), the law's constants (floats),
            ``shear_modulus`` as a text with its unit (``"15360.0 Pa"``) and
            ``relative_permittivity`` (float), as a design file's membrane table
            would give them.
        """
        return {
            "material": self.law,
            **{k: float(v) for k, v in self.constants.items()},
            "shear_modulus": f"{self.shear_modulus!r} Pa",
            "relative_permittivity": float(self.relative_permittivity),
        }

    def material(self):
        """The hcde material law of this set.

        Returns
        -------
        Material
            The law with this set's constants (dimensionless; the shear modulus
            belongs to the membrane design, not to the law).
        """

        return make_material(self.law, **self.constants)

    def describe(self) -> dict:
        """A JSON-ready description of the set, as ``hcde materials --json`` prints it.

        Returns
        -------
        dict
            name, elastomer, law, the law's constants, ``shear_modulus`` [Pa],
            ``relative_permittivity`` [-] (unstretched),
            ``relative_permittivity_per_prestretch`` [-] (0 for a constant
            permittivity), source, conditions, verification and
            ``viscoelastic``: None for an elastic set, else the parameter set's
            name, its equilibrium law and its branches (``shear_modulus`` [Pa],
            ``relaxation_time`` [s] each).
        """
        out = {
            "name": self.name,
            "elastomer": self.elastomer,
            "law": self.law,
            **{k: float(v) for k, v in self.constants.items()},
            "shear_modulus": self.shear_modulus,
            "relative_permittivity": self.relative_permittivity,
            "relative_permittivity_per_prestretch": self.permittivity_slope,
            "source": self.source,
            "conditions": self.conditions,
            "verification": self.verification,
            "viscoelastic": None,
        }
        if self.viscoelastic is not None:

            ps = parameter_set(self.viscoelastic)
            out["viscoelastic"] = {
                "parameter_set": ps.name,
                "equilibrium_law": ps.equilibrium["law"],
                "branches": [{"shear_modulus": b.shear_modulus, "relaxation_time": b.relaxation_time}
                             for b in ps.branches],
            }
        return out


# the expression of MembraneDesign.with_field_unit, so that the set reproduces Table 1 exactly
_TABLE1_MU = 1.73e7**2 * (4.7 * 8.8541878128e-12)

_PAPER = ("H. Wang, S. Cai, F. Carpi, Z. Suo, Computational model of hydrostatically coupled "
          "dielectric elastomer actuators, J. Appl. Mech. 79, 031008 (2012), Table 1 and Sec. 6")


def _from_viscoelastic(name: str, key: str, permittivity: float, permittivity_note: str) -> MaterialSet:
    """The equilibrium branch of a viscoelastic set as an elastic :class:`MaterialSet`."""

    ps = parameter_set(key)
    eq = ps.equilibrium
    return MaterialSet(
        name=name,
        elastomer="3M VHB 4910",
        law=eq["hcde_law"],
        constants=dict(eq["hcde_constants"]),
        shear_modulus=ps.shear_modulus,
        relative_permittivity=float(eq.get("relative_permittivity", permittivity)),
        source=ps.source,
        conditions=ps.conditions,
        verification=(f"equilibrium branch ({eq['law']}) as hcde's {eq['hcde_law']} law; "
                      f"{permittivity_note}; viscous branches: {ps.verification}"),
        viscoelastic=key,
    )


#: Wacker Elastosil Film 2030, Yeoh (C10, C20, C30) [Pa] (Hoffstadt et al. 2018, read in
#: Solano et al.'s Table 1)
_ELASTOSIL_C = (180.7e3, -16.7e3, 6.6e3)

#: names of sets that were offered before, and why they are not any more
DROPPED_SETS: dict[str, str] = {
    "vhb4905": (
        "it was a copy of the VHB 4910 constants of vhb4910-wang2012, not a fit of VHB 4905: no "
        "published VHB 4905 constants could be read (M. Mehnert, M. Hossain, P. Steinmann, Eur. "
        "J. Mech. A/Solids (2019) 103797, and Z. Liao, M. Hossain et al., Int. J. Non-Linear "
        "Mech. (2020) 103263, exist, but their tables were not seen); name vhb4910-wang2012 to "
        "take the VHB 4910 constants, or fit your tape's (hcde fit)"),
    "sylgard186-akbari2013": (
        "its constants (Gent, mu = 0.59 MPa, Jm = 30.04, eps_r = 2.8) were read only in a "
        "public code that cites S. Akbari, S. Rosset, H. R. Shea, Appl. Phys. Lett. 102, 071906 "
        "(2013), and the same code's own Sylgard 186 modulus (Y = 1.2 MPa, mu = 0.40 MPa) "
        "disagrees with them; the paper was not seen. Give the law and constants of your "
        "Sylgard 186 (material = \"gent\", jm, shear_modulus, relative_permittivity)"),
}


@functools.lru_cache(maxsize=1)
def _sets() -> dict[str, MaterialSet]:
    sets = [
        MaterialSet(
            name="vhb4910-wang2012",
            elastomer="3M VHB 4910",
            law="neo-hookean",
            constants={},
            # sqrt(mu/eps) = 1.73e7 V/m at eps_r = 4.7, which the paper rounds to 12.5 kPa
            shear_modulus=_TABLE1_MU,
            relative_permittivity=4.7,
            source=_PAPER,
            conditions=("fitted to the free stroke against voltage of the HCDE actuator "
                        "(prestretch 4, room temperature, voltage ramps); the paper gives "
                        "sqrt(mu/eps) = 1.73e7 V/m, mu = 12.5 kPa with eps_r = 4.7"),
            verification="checked against the paper's text (Table 1, Sec. 6)",
        ),
        MaterialSet(
            name="vhb4910-wang2012-force",
            elastomer="3M VHB 4910",
            law="neo-hookean",
            constants={},
            shear_modulus=15.0e3,
            relative_permittivity=4.7,
            source=_PAPER,
            conditions=("fitted to the blocking force against stroke of the same actuator; the "
                        "paper ascribes the difference from 12.5 kPa to viscoelasticity"),
            verification="checked against the paper's text (Sec. 6)",
        ),
        _from_viscoelastic(
            "vhb4910-hossain2012", "hossain2012", 4.7,
            "eps_r = 4.7 is the paper's VHB 4910 value (Wang et al. 2012), not part of this "
            "mechanical fit",
        ),
        _from_viscoelastic(
            "vhb4910-wang2016", "wang2016", 4.8,
            "eps_r = 4.8 from the same source; Gent jm = 3 (lambda_L^2 - 1) for the "
            "Arruda-Boyce locking stretch 5.99",
        ),
        MaterialSet(
            name="elastosil2030-hoffstadt2018",
            elastomer="Wacker Elastosil Film 2030 (silicone film, 100 µm)",
            law="yeoh",
            # C10 = 180.7, C20 = -16.7, C30 = 6.6 kPa: mu = 2 C10, k2 = C20/C10, k3 = C30/C10
            constants={"k2": _ELASTOSIL_C[1] / _ELASTOSIL_C[0],
                       "k3": _ELASTOSIL_C[2] / _ELASTOSIL_C[0]},
            shear_modulus=2.0 * _ELASTOSIL_C[0],
            # eps_r = 2.76 - 0.28 lambda (Hodgins & Seelecke), 2.48 unstretched
            relative_permittivity=2.48,
            permittivity_slope=-0.28,
            source=("Yeoh constants C10 = 180.7, C20 = -16.7, C30 = 6.6 kPa: T. Hoffstadt, "
                    "A. Koellnberger, J. Maas, Characterization of enhanced silicone materials "
                    "for dielectric elastomer transducers, ACTUATOR 2018 (16th Int. Conf. on New "
                    "Actuators), VDE, pp. 1-4, as tabulated (their Table 1) by C. Solano, "
                    "Y. Zhang, L. N. Cattafesta III, An electroacoustic lumped element model of a "
                    "dielectric elastomer membrane; eps_r = 2.76 - 0.28 lambda: M. Hodgins, "
                    "S. Seelecke, Smart Mater. Struct. 25, 095001 (2016), as quoted by Solano "
                    "et al. (their Eq. 32)"),
            conditions=("the conditions of the Yeoh fit (test, strain range, rate, temperature) "
                        "are in Hoffstadt et al. and were not seen; Solano et al. use the "
                        "constants for 100 µm films at equal-biaxial prestretches 1.15 and 1.38 "
                        "under dc voltages up to 5 kV, room conditions. Beyond a stretch of "
                        "about 1.6 the C30 term dominates: trust the law only where the fit was "
                        "made"),
            verification=("the constants as read in Solano et al.'s Table 1 reproduce that "
                          "paper's calculated resonances of a 25.4 mm square membrane, 417 Hz "
                          "at prestretch 1.15 and 580 Hz at 1.38 (their Table 4, from their "
                          "Eqs. 2, 16, 18, 25 and 29) through hcde's Yeoh law, to their "
                          "rounding (0.5 Hz) with air of 1.225 kg/m^3, which the paper does not "
                          "give (tests/materials/test_sets.py); Hoffstadt et al.'s paper itself not "
                          "seen. eps_r is the fit quoted by Solano et al., not checked against "
                          "Hodgins & Seelecke, whose lambda is a pure-shear prestretch (here "
                          "taken as the equal-biaxial one, as Solano et al. do)"),
        ),
    ]
    return {s.name: s for s in sets}


def __getattr__(name):
    # MATERIAL_SETS is built on first use: the viscoelastic module it reads loads only then
    if name == "MATERIAL_SETS":
        return _sets()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: named material sets by design-file name (built on first access)
MATERIAL_SETS: dict[str, MaterialSet]


def material_set(name: str) -> MaterialSet:
    """The named material set ``name``.

    Parameters
    ----------
    name : str
        The set's name as a design file writes it (``"vhb4910-wang2012"``);
        case and surrounding blanks do not matter.

    Returns
    -------
    MaterialSet
        The set, with its constants, source and conditions.

    Raises
    ------
    hcde.errors.ConfigError
        For an unknown name (the one-line message lists the known names), or a dropped
        one (the message says why it was dropped).
    """
    sets = _sets()
    key = str(name).strip().lower()
    key = short_names().get(key, key)
    if key in DROPPED_SETS:
        raise ConfigError(f"material set {key!r} was dropped: {DROPPED_SETS[key]}")
    if key not in sets:
        raise ConfigError(f"unknown material set {name!r}; known: {', '.join(sets)}")
    return sets[key]


def short_names() -> dict[str, str]:
    """Short names of the viscoelastic sets: the parameter set's name -> the set's name.

    Returns
    -------
    dict
        ``{"hossain2012": "vhb4910-hossain2012", "wang2016": "vhb4910-wang2016"}``: a design
        file's ``material = "hossain2012"`` is the set ``vhb4910-hossain2012``.
    """
    return {s.viscoelastic: s.name for s in _sets().values() if s.viscoelastic is not None}


def is_material_set(name) -> bool:
    """Whether a design file's ``material`` value names a set rather than a law.

    Parameters
    ----------
    name : object
        The ``material`` value (a law's name such as ``"gent"``, a set's name, or
        anything else a file may hold).

    Returns
    -------
    bool
        True for the name of a set of :data:`MATERIAL_SETS`, a short name of one
        (:func:`short_names`) or a dropped set (:data:`DROPPED_SETS`, which
        :func:`material_set` then refuses with its reason); False for a law's name and
        for any value that is not a string.
    """
    if not isinstance(name, str):
        return False

    key = name.strip().lower()
    if key.replace("_", "-").replace(" ", "-") in MATERIALS:  # a law: no need to build the sets
        return False
    return key in _sets() or key in short_names() or key in DROPPED_SETS


#: the keys a set fills; a table that gives one of a group keeps its own
_MODULUS_KEYS = ("shear_modulus", "field_unit", "c1", "c2")


def expand_material_sets(tables: dict, *, branches: bool = False) -> dict:
    """Design-file tables with every named ``material`` replaced by the set's keys.

    In a table whose ``material`` names a set, the set's law replaces the name
    and its constants, ``shear_modulus`` and ``relative_permittivity`` are added
    unless the table gives them (any of shear_modulus, field_unit, c1, c2 counts
    as giving the modulus). A set whose permittivity depends on the prestretch
    (``permittivity_slope``) gives it at the table's prestretch, and at the prestretch
    of a [top] or [bottom] table that takes the set from [membrane].

    Parameters
    ----------
    tables : dict
        Maps "membrane", "top", "bottom" (and "fluid") to their keys, as in a
        design file (values as the file gives them: texts with units or numbers).
    branches : bool, optional
        Whether the design file reads viscous branches (``[[membrane.branches]]``,
        and ``material = "hossain2012"`` naming a viscoelastic parameter set). Then
        a viscoelastic set becomes that material name, which brings the equilibrium
        law and the branches; the modulus and the permittivity are added as above.
        Default False.

    Returns
    -------
    dict
        The same tables (copies), with the sets' keys filled in; ``tables`` itself
        is not changed. A ``material`` that names no set (a law) is left as it is.
    """
    out = {}
    for table, entries in tables.items():
        entries = dict(entries)
        if table != "fluid" and is_material_set(entries.get("material")):
            named = material_set(entries["material"])
            given = set(entries)
            if branches and named.viscoelastic is not None:
                entries["material"] = named.viscoelastic
                if not given & set(_MODULUS_KEYS):  # the set's modulus over a shared table's
                    entries["shear_modulus"] = f"{named.shear_modulus!r} Pa"
                entries.setdefault("relative_permittivity", float(named.relative_permittivity))
                out[table] = entries
                continue
            for key, value in named.design_entries().items():
                if key == "material":
                    entries[key] = value
                elif key == "shear_modulus":
                    if not given & set(_MODULUS_KEYS):
                        entries[key] = value
                elif key not in given:
                    entries[key] = value
            _permittivity_at_prestretch(entries, named, given)
        out[table] = entries
    shared = tables.get("membrane", {})
    if is_material_set(shared.get("material")) and "relative_permittivity" not in shared:
        named = material_set(shared["material"])
        for side in ("top", "bottom"):
            own = tables.get(side)
            if own is not None and "material" not in own and named.permittivity_slope:
                _permittivity_at_prestretch(out[side], named, set(own))
    return out


def _permittivity_at_prestretch(entries: dict, named: MaterialSet, given: set) -> None:
    """The set's permittivity at the table's own prestretch, unless the table gives one."""
    if not named.permittivity_slope or "relative_permittivity" in given or \
            "prestretch" not in entries:
        return
    try:
        prestretch = parse_quantity(entries["prestretch"], "dimensionless", "prestretch")
    except ValueError:  # the design reader reports it, with the table's name
        return
    entries["relative_permittivity"] = named.permittivity_at(prestretch)
