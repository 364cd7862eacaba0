"""The one exception tree of hcde.

Every failure the package can diagnose is an :class:`HCDEError`. Errors of the
input (a design, a load, a data file) also subclass :class:`ValueError`, so
that callers that only know the standard library still catch them.
"""

from __future__ import annotations


class HCDEError(Exception):
    """Base class of every error raised by hcde."""


class ConfigError(HCDEError, ValueError):
    """A design, load or option is out of its allowed range or of the wrong kind."""


class UnitError(ConfigError):
    """A quantity was given in a unit of the wrong kind, or without a needed unit."""


class DataError(ConfigError):
    """A measured-data file is malformed (missing column, bad cell, unit mismatch)."""


class SolverError(HCDEError):
    """The numerical solution could not be obtained or failed verification."""


class NoEquilibrium(SolverError):
    """No equilibrium state exists for the requested load or fluid volume."""


class NotConverged(SolverError):
    """Newton iterations did not reach the tolerance; the state is not trustworthy."""


class FoldPassed(NoEquilibrium):
    """The requested load lies beyond a fold (e.g. above the maximum voltage).

    Parameters
    ----------
    message : str
        What was asked and where the limit is (SI, with normalised twins).
    limit : float, optional
        The load at the limit, SI (e.g. the maximum voltage [V]).
    limit_name : str, default ""
        What the limit is, e.g. "max_voltage" or "max_force".

    Attributes
    ----------
    limit : float or None
        The load at the limit, SI.
    limit_name : str
        What the limit is.
    """

    def __init__(self, message: str, *, limit: float | None = None, limit_name: str = ""):
        super().__init__(message)
        self.limit = limit
        self.limit_name = limit_name


class Infeasible(NoEquilibrium):
    """The design cannot do what is asked (no equilibrium holds its fluid, its branch does not
    reach the load): an answer about the design, not a failure of the solver."""


class StrokeNotReached(Infeasible):
    """The voltage branch from rest ends before the stroke asked for.

    Parameters
    ----------
    message : str
        The stroke asked for, the largest the branch reaches and why it ends there.
    largest_stroke : float, optional
        The largest apical displacement along the branch from rest [m].
    reason : str, default ""
        Why the branch goes no further (e.g. "max_displacement", "loss_of_tension").

    Attributes
    ----------
    largest_stroke : float or None
        The largest apical displacement along the branch from rest [m].
    reason : str
        Why the branch goes no further.
    """

    def __init__(self, message: str, *, largest_stroke: float | None = None, reason: str = ""):
        super().__init__(message)
        self.largest_stroke = largest_stroke
        self.reason = reason


class ResourceLimit(SolverError):
    """A bound on the work (nodes of a trace, points of a survey) was reached: not a physical end."""


class StretchLimit(SolverError):
    """The material reached its stretch limit (e.g. Gent locking, I - 3 -> Jm)."""


class MaterialInstability(SolverError):
    """The tangent modulus ds1/dl1 reached zero: electromechanical instability, singular equations."""


class LossOfTension(SolverError):
    """A principal stress became non-positive: the membrane wrinkles and membrane theory fails."""
