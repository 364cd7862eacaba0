"""The actuator in time: viscoelastic stepping, creep, relaxation, drives and dynamics.

Modules, from the bottom up:

* :mod:`~hcde.time.stepper`: :func:`integrate`, the adaptive driver of the internal
  variables (backward Euler and BDF2 with error control).
* :mod:`~hcde.time.loads`: voltages as functions of time (:class:`Ramp`, :class:`Sine`,
  :class:`Table`), with their breakpoints.
* :mod:`~hcde.time.creep`: the actuator in time, creep and force relaxation.
* :mod:`~hcde.time.checks`: failure margins at every accepted step, a status per output time.
* :mod:`~hcde.time.drive`: drives by a waveform, snap voltage of a ramp, energy per
  cycle, the map of t* over voltage.
* :mod:`~hcde.time.coefficients`: the mass and the fluid's damping of the drive with
  inertia, at a reference state or followed along the static branch.
* :mod:`~hcde.time.dynamics`: the drive with inertia (membranes and fluid), the fluid's
  damping, the branches and the source's resistance, in time.
* :mod:`~hcde.time.force`: a punch held at a force.
* :mod:`~hcde.time.vibration`: complex modulus factor, Ritz vibration of a flat membrane.
* :mod:`~hcde.time.smallsignal`: the small signal of the history membranes at a relaxed
  bias (each branch with its complex stiffness), condensed on the fluid volume moved;
  the branch's tangent, the static gain.
* :mod:`~hcde.time.lens`, :mod:`~hcde.time.fluid`, :mod:`~hcde.time.stokes`,
  :mod:`~hcde.time.impedance`: the deformed lens, its potential flow, its unsteady Stokes
  flow (scikit-fem) and the fluid's impedance at any frequency and viscosity.
* :mod:`~hcde.time.response`: the 1-DOF oscillator, resonance, bandwidth, quality factor.
* :mod:`~hcde.time.oscillator`: :func:`frequency_response` from a design and a bias.

The viscous branch laws and their parameter sets are materials
(:mod:`hcde.materials.branches`, :mod:`hcde.materials.viscous`,
:mod:`hcde.materials.viscous_sets`); they are re-exported here, where the time-dependent
commands use them. Names are imported on first use, so that importing one module of
this package does not import the finite elements of another.
"""

from hcde.lazy import lazy_names

#: public name -> the module that defines it
_EXPORTS = {
    **dict.fromkeys(("Viscoelastic", "ViscousBranch"), "hcde.materials.branches"),
    **dict.fromkeys(("flat_tension", "prestretch_history", "step_relaxation"),
                    "hcde.materials.viscous_history"),
    **dict.fromkeys(("PARAMETER_SETS", "ParameterSet", "parameter_set"),
                    "hcde.materials.viscous_sets"),
    **dict.fromkeys(("J01", "bessel_frequency", "complex_modulus_factor", "parabolic_modes",
                     "ritz_frequencies"), "hcde.time.vibration"),
    **dict.fromkeys(("WAVEFORMS", "Ramp", "Sine", "Step", "Table"), "hcde.time.loads"),
    **dict.fromkeys(("DynamicResult", "dynamic_drive"), "hcde.time.dynamics"),
    **dict.fromkeys(("CoefficientTable", "DynamicModel", "dynamic_model"),
                    "hcde.time.coefficients"),
    **dict.fromkeys(("STATUS_MESSAGES", "Frozen", "TimeResult", "integrate"), "hcde.time.stepper"),
    **dict.fromkeys(("DEFAULT_FLUID_DENSITY", "DEFAULT_FLUID_VISCOSITY", "DEFAULT_MEMBRANE_DENSITY",
                     "ResponseModel", "build_model", "build_oscillator", "frequency_response",
                     "material_constants"), "hcde.time.oscillator"),
    **dict.fromkeys(("FrequencyResponse", "Oscillator", "complex_stiffness"), "hcde.time.response"),
    **dict.fromkeys(("MembraneSignal", "PairSignal", "QuasiStaticMode", "branch_factor",
                     "pair_signal", "quasi_static_mode", "static_gain_fd"),
                    "hcde.time.smallsignal"),
    **dict.fromkeys(("FluidImpedance", "Realization", "fluid_impedance"), "hcde.time.impedance"),
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_names(__name__, _EXPORTS, globals())
