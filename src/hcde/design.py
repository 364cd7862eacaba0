"""Designs of membranes and actuators, in SI, validated when built.

A :class:`MembraneDesign` is one clamped membrane; an :class:`ActuatorDesign`
is the passive top membrane, the active bottom membrane and the sealed fluid
between them. All values are SI; :mod:`hcde.io.config` reads them with units
from TOML. Each design also carries the units of the normalisation of the
physics notes (length A, pressure mu H / A, voltage H sqrt(mu/eps), ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from hcde.errors import ConfigError
from hcde.materials import Material, NeoHookean
from hcde.materials.branches import ViscousBranch
from hcde.units import quoted, shown_range

#: vacuum permittivity [F/m]
EPSILON_0 = 8.8541878128e-12


#: the kind of quantity of each SI unit a design checks, so that its messages quote values
#: in the text units (mm, mm^3, MV/m) a user reads everywhere else
_KINDS = {"m": "length", "m^3": "volume", "V/m": "field"}


def _require(name: str, value, low: float, high: float = math.inf, *, low_open=True, unit=""):
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if ok:
        ok = (value > low if low_open else value >= low) and value <= high
    if not ok:
        kind = _KINDS.get(unit)
        if kind is not None:
            rng = shown_range(low, high, kind, low_open=low_open)
            got = quoted(value, kind) if _number(value) else repr(value)
            raise ConfigError(f"{name} must be a finite number in {rng}; got {got}")
        lo = "(" if low_open else "["
        hi = f"{high:g}]" if math.isfinite(high) else "inf)"
        u = f" {unit}" if unit else ""
        raise ConfigError(f"{name} must be a finite number in {lo}{low:g}, {hi}{u}; got {value!r}")


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@dataclass(frozen=True)
class MembraneDesign:
    """One prestretched, clamped elastomer membrane (SI), checked when built.

    The properties give the units of the normalisation of the physics notes
    (:attr:`length_unit` A, :attr:`pressure_unit` mu H / A, :attr:`voltage_unit`
    H sqrt(mu/eps), ...).

    Parameters
    ----------
    ring_radius : float, default 10e-3
        Radius a of the clamping ring [m], > 0.
    prestretch : float, default 4.0
        Equi-biaxial prestretch lambda_p = a / A [-], in (1, 50].
    thickness : float, default 60.6e-6
        Prestretched thickness [m], > 0 and below ``ring_radius``; the undeformed
        thickness is H = thickness * prestretch^2.
    material : hcde.materials.Material, optional
        Stretch energy, normalised by mu; :class:`~hcde.NeoHookean` by default.
    shear_modulus : float, default 12.5e3
        Small-strain shear modulus mu [Pa], > 0.
    relative_permittivity : float, default 4.7
        eps / eps0 [-], > 0.
    branches : tuple of hcde.time.ViscousBranch, default ()
        Viscous branches on top of the stretch energy (G_i [Pa], tau_i [s]); empty:
        elastic. Only the time-dependent commands use them.
    density : float, default 960.0
        Mass density [kg/m^3], >= 0 (0: no membrane inertia).

    Raises
    ------
    hcde.errors.ConfigError
        If a value is out of its range or of the wrong kind.
    """

    ring_radius: float = 10e-3  #: radius a of the clamping ring [m], > 0
    prestretch: float = 4.0  #: equi-biaxial prestretch a/A [-], > 1
    thickness: float = 60.6e-6  #: prestretched thickness [m], > 0 (undeformed H = thickness * prestretch^2)
    material: Material = field(default_factory=NeoHookean)  #: stretch energy (normalised by mu)
    shear_modulus: float = 12.5e3  #: small-strain shear modulus mu [Pa], > 0
    relative_permittivity: float = 4.7  #: eps / eps0 [-], > 0
    #: viscous branches on top of the stretch energy (:class:`hcde.time.ViscousBranch`,
    #: G_i [Pa] and tau_i [s]); empty: elastic. Only the time-dependent commands use them.
    branches: tuple = ()
    density: float = 960.0  #: mass density [kg/m^3], >= 0 (0: no membrane inertia)

    def __post_init__(self):
        branches = tuple(self.branches)
        for i, b in enumerate(branches):
            if not isinstance(b, ViscousBranch):
                raise ConfigError(f"branches[{i}] must be a ViscousBranch, got {type(b).__name__}")
        object.__setattr__(self, "branches", branches)
        _require("density", self.density, 0.0, low_open=False, unit="kg/m^3")
        _require("ring_radius", self.ring_radius, 0.0, unit="m")
        _require("prestretch", self.prestretch, 1.0, 50.0)
        _require("thickness", self.thickness, 0.0, unit="m")
        _require("shear_modulus", self.shear_modulus, 0.0, unit="Pa")
        _require("relative_permittivity", self.relative_permittivity, 0.0)
        if not isinstance(self.material, Material):
            raise ConfigError(f"material must be a hcde Material, got {type(self.material).__name__}")
        if self.thickness >= self.ring_radius:
            raise ConfigError(
                f"thickness {quoted(self.thickness, 'length')} must be much smaller than "
                f"ring_radius {quoted(self.ring_radius, 'length')}: hcde is a membrane model"
            )

    # --- the units of the normalisation -------------------------------------------------
    @property
    def undeformed_radius(self) -> float:
        """Undeformed radius A = a / lambda_p [m]: the unit of length."""
        return self.ring_radius / self.prestretch

    @property
    def undeformed_thickness(self) -> float:
        """Undeformed thickness H = thickness * lambda_p^2 [m]."""
        return self.thickness * self.prestretch**2

    @property
    def permittivity(self) -> float:
        """Permittivity eps = eps_r eps0 [F/m]."""
        return self.relative_permittivity * EPSILON_0

    @property
    def field_unit(self) -> float:
        """Unit of nominal and true field, sqrt(mu / eps) [V/m]."""
        return math.sqrt(self.shear_modulus / self.permittivity)

    @property
    def voltage_unit(self) -> float:
        """Unit of voltage, H sqrt(mu / eps) [V]."""
        return self.undeformed_thickness * self.field_unit

    @property
    def pressure_unit(self) -> float:
        """Unit of pressure, mu H / A [Pa]."""
        return self.shear_modulus * self.undeformed_thickness / self.undeformed_radius

    @property
    def force_unit(self) -> float:
        """Unit of force, mu A H [N]."""
        return self.shear_modulus * self.undeformed_radius * self.undeformed_thickness

    @property
    def volume_unit(self) -> float:
        """Unit of volume, A^3 [m^3]."""
        return self.undeformed_radius**3

    @property
    def length_unit(self) -> float:
        """Unit of length, the undeformed radius A [m]."""
        return self.undeformed_radius

    def with_field_unit(self, field_unit: float) -> MembraneDesign:
        """The same membrane with mu set so that sqrt(mu/eps) equals ``field_unit``.

        Parameters
        ----------
        field_unit : float
            The wanted sqrt(mu/eps) [V/m], > 0.

        Returns
        -------
        MembraneDesign
            A copy with ``shear_modulus = field_unit**2 * permittivity`` [Pa].

        Raises
        ------
        hcde.errors.ConfigError
            If ``field_unit`` is not a finite number > 0.
        """
        _require("field_unit", field_unit, 0.0, unit="V/m")
        return replace(self, shear_modulus=field_unit**2 * self.permittivity)


#: the default grid tolerance: the largest estimated discretisation error of a state
#: (relative, see hcde.actuator.grid) returned without refining its grid
DEFAULT_GRID_TOLERANCE = 1e-8
#: the range a grid tolerance is checked against
GRID_TOLERANCE_RANGE = (1e-13, 1e-2)


def check_grid_tolerance(value, name: str = "grid_tolerance") -> float:
    """``value`` as a grid tolerance, or a one-line :class:`~hcde.errors.ConfigError`."""
    low, high = GRID_TOLERANCE_RANGE
    bad = ConfigError(f"{name} must be a number in [{low:g}, {high:g}], got {value!r}")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise bad
    if not (math.isfinite(value) and low <= value <= high):
        raise bad
    return float(value)


@dataclass(frozen=True)
class ActuatorDesign:
    """Passive top membrane, active bottom membrane and the sealed fluid (SI).

    The fluid is given by exactly one of ``apex_height`` and ``volume``.

    Parameters
    ----------
    top : MembraneDesign, optional
        The passive top membrane (the one the punch presses).
    bottom : MembraneDesign, optional
        The active bottom membrane (the one under voltage).
    apex_height : float or None, default 1.78e-3
        Rest apex height h0 of the top membrane [m], > 0 and at most 5 ring radii
        (for identical membranes, of both).
    volume : float or None, default None
        Total fluid volume 2 V0 between the membranes [m^3], > 0 (the rest state is
        symmetric when the membranes are identical).
    name : str, default "design"
        A name for reports.
    inherited : tuple of (str, str), default ()
        What a design file took from its ``based_on`` named set, as (key, value text)
        pairs, e.g. (("shear_modulus", "12.5 kPa"),); it says where values came from,
        not what they are, so it takes no part in ``==``.
    fluid_density : float, default 1000.0
        Density of the fluid [kg/m^3], >= 0 (0: no fluid inertia).
    fluid_viscosity : float, default 1e-3
        Dynamic viscosity of the fluid [Pa s], >= 0 (0: no viscous damping).
    fluid : str or None, default None
        The named fluid (:data:`hcde.materials.fluids.FLUIDS`) the density and viscosity
        were taken from, for reports; None when they were given as numbers.
    prestretched : float or None, default None
        History before t = 0 of the time-dependent commands: how long the flat
        prestretch was held [s], >= 0; None: the branches are relaxed at the rest
        state.
    filled : float or None, default None
        How long the fill was held after that [s], >= 0.
    spec : tuple of (str, str), default ()
        The named specifications the design is held to, as (kind, name) pairs, e.g.
        (("braille", "standard"),) (:mod:`hcde.specs`; a design file's ``[spec]``
        table); they say what the design is for, not what it is, so they take no
        part in ``==``.
    grid_tolerance : float or None, default None
        The grid's error control (:mod:`hcde.actuator.grid`): the largest estimated
        discretisation error of a returned state, in [1e-13, 1e-2]; None: the
        default, 1e-8 (an :class:`~hcde.Actuator`'s own ``grid_tolerance`` overrides
        it). A numerical setting, not the actuator's: no part in ``==``.

    Raises
    ------
    hcde.errors.ConfigError
        If the fluid is not given exactly once or a value is out of its range.
    """

    top: MembraneDesign = field(default_factory=MembraneDesign)
    bottom: MembraneDesign = field(default_factory=MembraneDesign)
    apex_height: float | None = 1.78e-3  #: rest apex height h0 [m], > 0
    volume: float | None = None  #: total fluid volume 2 V0 [m^3], > 0
    name: str = "design"
    #: what a design file took from its ``based_on`` named set: ((key, value text), ...),
    #: e.g. (("shear_modulus", "12.5 kPa"),); empty when every value was given. It says
    #: where the values came from, not what they are, so it takes no part in ==.
    inherited: tuple[tuple[str, str], ...] = field(default=(), compare=False, repr=False)
    fluid_density: float = 1000.0  #: [kg/m^3], >= 0 (0: no fluid inertia)
    fluid_viscosity: float = 1e-3  #: [Pa s], >= 0 (0: no viscous damping)
    fluid: str | None = None  #: the named fluid its density and viscosity came from
    #: history before t = 0 of the time-dependent commands [s]: the flat prestretch held
    #: for ``prestretched``, then the fill held for ``filled``; None: the branches are
    #: relaxed at the rest state (the default initial condition)
    prestretched: float | None = None
    filled: float | None = None
    #: the named specifications the design is held to: ((kind, name), ...), e.g.
    #: (("braille", "standard"),); no part in ==
    spec: tuple[tuple[str, str], ...] = field(default=(), compare=False, repr=False)
    #: the grid tolerance of its actuators (None: DEFAULT_GRID_TOLERANCE); no part in ==
    grid_tolerance: float | None = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        if self.grid_tolerance is not None:
            check_grid_tolerance(self.grid_tolerance)
        _require("fluid_density", self.fluid_density, 0.0, low_open=False, unit="kg/m^3")
        _require("fluid_viscosity", self.fluid_viscosity, 0.0, low_open=False, unit="Pa s")
        for key in ("prestretched", "filled"):
            value = getattr(self, key)
            if value is not None:
                _require(key, value, 0.0, low_open=False, unit="s")
        if (self.apex_height is None) == (self.volume is None):
            raise ConfigError("fluid: give exactly one of apex_height or volume")
        if self.apex_height is not None:
            _require("apex_height", self.apex_height, 0.0, unit="m")
            if self.apex_height > 5.0 * self.top.ring_radius:
                raise ConfigError(
                    f"apex_height must be in "
                    f"{shown_range(0.0, 5 * self.top.ring_radius, 'length', low_open=True)} "
                    f"(5 ring radii); got {quoted(self.apex_height, 'length')}"
                )
        if self.volume is not None:
            _require("volume", self.volume, 0.0, unit="m^3")

    @property
    def identical(self) -> bool:
        """True when both membranes are the same design (the symmetric actuator)."""
        return self.top == self.bottom

    def with_membranes(self, **changes) -> ActuatorDesign:
        """A copy with the same change applied to both membranes.

        Parameters
        ----------
        **changes
            Fields of :class:`MembraneDesign` and their new values (SI), e.g.
            ``shear_modulus=15e3``.

        Returns
        -------
        ActuatorDesign
            The changed design (checked again).
        """
        return replace(self, top=replace(self.top, **changes), bottom=replace(self.bottom, **changes))


def table1_design(*, shear_modulus: float | None = None, field_unit: float | None = 1.73e7) -> ActuatorDesign:
    """The actuator of the paper's Table 1 (VHB 4910, lambda_p = 4, h0 = 1.78 mm).

    Two identical neo-Hookean membranes: ring radius 10 mm, prestretched thickness
    60.6 um, eps = 4.7 eps0, rest apex height 1.78 mm.

    Parameters
    ----------
    shear_modulus : float, optional
        Shear modulus mu [Pa]; ``15e3`` is the paper's fit to the force curve. When
        given, ``field_unit`` is ignored.
    field_unit : float or None, default 1.73e7
        sqrt(mu/eps) [V/m] that sets mu (the paper's fit to the voltage curve, mu =
        12.5 kPa); None keeps mu = 12.5 kPa exactly.

    Returns
    -------
    ActuatorDesign
        The design, named "table1".

    Examples
    --------
    >>> from hcde import table1_design
    >>> design = table1_design()
    >>> round(design.top.shear_modulus)          # [Pa]
    12455
    >>> round(design.top.length_unit * 1e3, 3)   # A [mm]
    2.5
    """
    membrane = MembraneDesign(
        ring_radius=10e-3,
        prestretch=4.0,
        thickness=60.6e-6,
        material=NeoHookean(),
        shear_modulus=12.5e3,
        relative_permittivity=4.7,
    )
    if shear_modulus is not None:
        membrane = replace(membrane, shear_modulus=shear_modulus)
    elif field_unit is not None:
        membrane = membrane.with_field_unit(field_unit)
    return ActuatorDesign(top=membrane, bottom=membrane, apex_height=1.78e-3, name="table1")


@dataclass(frozen=True)
class NamedDesign:
    """A parameter set that design files can start from with ``based_on = "NAME"``.

    Parameters
    ----------
    design : ActuatorDesign
        The design, SI.
    source : str
        Where its values come from (a paper, a data sheet), one line.
    """

    design: ActuatorDesign  #: the design, SI
    source: str  #: where its values come from (a paper, a data sheet), one line


#: Named designs by name; :func:`register_design` adds to it.
NAMED_DESIGNS: dict[str, NamedDesign] = {}


def register_design(name: str, design: ActuatorDesign, source: str) -> None:
    """Make ``design`` available to design files as ``based_on = "name"``.

    Parameters
    ----------
    name : str
        The name, not empty; an existing name is replaced.
    design : ActuatorDesign
        The design, SI.
    source : str
        Where its values come from, one line.

    Raises
    ------
    hcde.errors.ConfigError
        If ``name`` is empty or ``design`` is not an :class:`ActuatorDesign`.
    """
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(f"a named design needs a non-empty name, got {name!r}")
    if not isinstance(design, ActuatorDesign):
        raise ConfigError(f"{name}: expected an ActuatorDesign, got {type(design).__name__}")
    NAMED_DESIGNS[name] = NamedDesign(design, str(source))


def named_design(name) -> NamedDesign:
    """The named design ``name``, as registered with :func:`register_design`.

    Parameters
    ----------
    name : str
        A key of :data:`NAMED_DESIGNS`, e.g. "table1".

    Returns
    -------
    NamedDesign
        The design and its source.

    Raises
    ------
    hcde.errors.ConfigError
        If the name is unknown (a one-line message listing the known names).
    """
    if not isinstance(name, str) or name not in NAMED_DESIGNS:
        raise ConfigError(
            f"based_on: unknown named design {name!r}; known: {', '.join(NAMED_DESIGNS)}"
        )
    return NAMED_DESIGNS[name]


register_design(
    "table1", table1_design(),
    "Wang, Cai, Carpi & Suo, J. Appl. Mech. 79, 031008 (2012), Table 1: VHB 4910, "
    "neo-Hookean, prestretch 4, 60.6 um, ring radius 10 mm, sqrt(mu/eps) = 1.73e7 V/m at "
    "eps_r = 4.7, apex height 1.78 mm",
)
