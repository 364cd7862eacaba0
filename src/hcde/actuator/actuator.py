"""The actuator: one design's equilibria under voltage and punch, with its caches.

:class:`Actuator` is the facade of this folder. It turns an
:class:`~hcde.design.ActuatorDesign` into the normalised pair of membranes
(:mod:`~hcde.actuator.pair`) and keeps what is costly to find again: the rest state
(:mod:`~hcde.actuator.rest`), the voltage branch from rest and the punch branches
(:mod:`~hcde.actuator.branches`). Its states come from one builder
(:mod:`~hcde.actuator.states`) with one verdict (:mod:`~hcde.actuator.verdict`); a
state or a sweep below the maximum voltage ramps from rest (:mod:`~hcde.actuator.ramps`).
"""

from __future__ import annotations

import numpy as np

from hcde import limits
from hcde.actuator.branches import (
    punch_state,
    stable_voltage_state,
    trace_punch_branch,
    trace_voltage_branch,
)
from hcde.actuator.grid import state_pair
from hcde.actuator.loads import check_prestretch, solve_load
from hcde.actuator.pair import Pair, PairProblem, SolvedPoint, build_pair, pair_profiles
from hcde.actuator.problems import free_problem, height_problem, punch_problem
from hcde.actuator.rest import rest_at_volume, rest_state
from hcde.actuator.states import build_state, solve_point
from hcde.actuator.verdict import STATE_PARAMETERS, central_slopes, count_verdict
from hcde.design import DEFAULT_GRID_TOLERANCE, ActuatorDesign, check_grid_tolerance, table1_design
from hcde.membrane.model import DEFAULT_STEPS
from hcde.results import MembraneProfile, State


class Actuator:
    """Equilibria of one actuator design: rest, voltage, punch, and their stability.

    The design is turned once into the normalised pair of membranes; the rest state,
    the voltage branch from rest and the punch branches are computed when first
    needed and cached. Loads are SI by default, normalised with ``normalized=True``.

    Parameters
    ----------
    design : ActuatorDesign, optional
        The actuator; the paper's Table 1 (:func:`~hcde.table1_design`) by default.
    steps : int, default 120
        RK4 steps per membrane shot (accuracy against speed).
    pair : hcde.actuator.pair.Pair, optional
        The normalised pair to solve instead of the design's own (membranes that carry a
        frozen viscous history, :class:`hcde.time.creep.FrozenActuator`).
    total_volume : float, optional
        The fluid's total volume / A^3 (top units), with ``rest_guess``: the rest state
        is then the pair's at this volume, solved from the guess.
    rest_guess : State, optional
        The start of that rest state (another actuator's rest).
    rest : State, optional
        The rest state, already solved on this pair.
    grid_tolerance : float, optional
        The largest estimated discretisation error of a returned state (relative,
        :mod:`hcde.actuator.grid`): a membrane's grid is refined above it, and a state
        that stays above it is flagged "inaccurate"; the design's, else 1e-8.

    Attributes
    ----------
    design : ActuatorDesign
        The design solved.
    pair : hcde.actuator.pair.Pair
        The normalised pair of membranes that the solvers work on.
    steps : int
        RK4 steps per membrane shot.

    Raises
    ------
    hcde.errors.ConfigError
        If a membrane's prestretch is at or beyond its material's stretch limit.

    Examples
    --------
    >>> from hcde import Actuator
    >>> act = Actuator()                          # the paper's Table 1 actuator
    >>> state = act.solve(voltage=2500.0)         # SI: volts
    >>> round(state.apical_displacement * 1e3, 3)  # [mm], downward
    0.451
    >>> state.verdict
    'ok'
    """

    def __init__(self, design: ActuatorDesign | None = None, *, steps: int = DEFAULT_STEPS,
                 pair: Pair | None = None, total_volume: float | None = None,
                 rest_guess: State | None = None, rest: State | None = None,
                 grid_tolerance: float | None = None):
        self.design = design if design is not None else table1_design()
        tol = self.design.grid_tolerance if grid_tolerance is None else grid_tolerance
        self.grid_tolerance = DEFAULT_GRID_TOLERANCE if tol is None else check_grid_tolerance(tol)
        check_prestretch(self.design)
        self.pair = build_pair(self.design, steps) if pair is None else pair
        self.steps = steps
        self._total = total_volume
        self._rest_guess = rest_guess
        self._rest = rest
        self._rest_problem: PairProblem | None = None  #: its problem, with its Jacobian
        self._voltage_branch = None  # the whole branch from rest, cached
        self._stable_branch = None  # the branch from rest up to its limit, cached
        self._punch_branches: dict[float, object] = {}  # by e2

    def __getstate__(self) -> dict:
        # a traced voltage branch holds its continuation engine's closures, and a problem its
        # last evaluation's: neither pickles. A pickled actuator (sent to another process)
        # keeps its states and traces or sets up those again when needed
        state = self.__dict__.copy()
        state["_voltage_branch"] = state["_stable_branch"] = state["_rest_problem"] = None
        return state

    @property
    def a_ratio(self) -> float:
        """Undeformed radius of the bottom membrane over that of the top, A_bottom / A_top [-]."""
        return self.design.bottom.length_unit / self.design.top.length_unit

    def e2_of(self, voltage: float, *, normalized: bool = False) -> float:
        """The squared normalised voltage e2 of a voltage on the bottom membrane.

        Parameters
        ----------
        voltage : float
            Voltage on the bottom membrane [V] (normalised, Phi / (H sqrt(mu/eps)),
            with ``normalized=True``); >= 0.
        normalized : bool, default False
            ``voltage`` is normalised instead of SI.

        Returns
        -------
        float
            e2 = (Phi / (H sqrt(mu/eps)))^2 in the bottom membrane's units [-].

        Raises
        ------
        hcde.errors.ConfigError
            If ``voltage`` is not a finite number >= 0.
        """
        v = limits.check("voltage", voltage)
        e = v if normalized else v / self.design.bottom.voltage_unit
        return e * e

    def voltage_problem(self, e2: float) -> PairProblem:
        """The free pair at the squared normalised field ``e2`` [-] and the rest's fluid.

        Parameters
        ----------
        e2 : float
            Squared normalised voltage of the bottom membrane [-].

        Returns
        -------
        PairProblem
            Unknowns (st, p, sb) (:mod:`hcde.actuator.problems`).
        """
        return free_problem(self.pair, self.total_volume, e2)

    def height_problem(self, h_top: float) -> PairProblem:
        """The free pair with the top's apex at ``h_top`` / A; the voltage is the unknown.

        Parameters
        ----------
        h_top : float
            Apex height of the top membrane / A_top [-].

        Returns
        -------
        PairProblem
        """
        return height_problem(self.pair, self.total_volume, h_top)

    def punch_problem(self, e2: float, *, B=None, height=None, force=None,
                      contact=None) -> PairProblem:
        """The punched pair at ``e2`` under one punch load (normalised, top units).

        Parameters
        ----------
        e2 : float
            Squared normalised voltage of the bottom membrane [-].
        B, height, force, contact : float, optional
            Exactly one: reference contact radius / A, punch face height / A, force /
            (mu A H), deformed contact radius / A.

        Returns
        -------
        PairProblem
        """
        return punch_problem(self.pair, self.total_volume, e2, B=B, height=height, force=force,
                             contact=contact)

    def build_state(self, problem: PairProblem, pt: SolvedPoint, control: str, *,
                    rest_height: float | None = None, **options) -> State:
        """The one builder of a :class:`State` (:func:`hcde.actuator.states.build_state`).

        Parameters
        ----------
        problem : PairProblem
            The problem solved.
        pt : SolvedPoint
            Its solution (:func:`hcde.actuator.states.solve_point`).
        control : str
            What the load holds ("rest", "voltage", "displacement", "force",
            "contact_radius").
        rest_height : float, optional
            Rest apex height / A from which the stroke counts; by default this actuator's
            rest (a rest state's own).
        **options
            ``stability``, ``status``, ``message``, ``before_first_fold``.

        Returns
        -------
        State
        """
        if rest_height is None and control != "rest":
            rest_height = (self._rest.normalized("top_apex_height") if self._rest is not None
                           else 0.0)
        return build_state(self.pair, self.design, self.steps, problem, pt, control,
                           rest_height=rest_height, grid_tolerance=self.grid_tolerance, **options)

    def stability_sum(self, st, p, B, sb, e2, *, control="voltage") -> float:
        return self.stability(st, p, B, sb, e2, control=control)[0]

    stability_sum.__doc__ = f"""dp_top/dV_top + dp_bot/dV_bot in top units (central differences).

    > 0 is stable while both membranes are before the volume maximum of their
    characteristics; :meth:`stability` gives the verdict in every case.
{STATE_PARAMETERS}

    Returns
    -------
    float
        The stability sum, normalised in top units.

    Raises
    ------
    hcde.errors.SolverError
        If a shot of the slopes fails (a state at a boundary of the equations).
    """

    def stability(self, st, p, B, sb, e2, *, control="voltage") -> tuple[float, bool, str]:
        return count_verdict(self.pair, *central_slopes(self.pair, st, p, B, sb, e2, control))

    stability.__doc__ = f"""(stability sum, stable, note), from central differences.

    The count of unstable modes of the pair at fixed fluid volume, from each
    membrane's characteristic at its fixed load (:mod:`hcde.actuator.verdict`).
{STATE_PARAMETERS}

    Returns
    -------
    total : float
        dp_top/dV_top + dp_bot/dV_bot in top units.
    stable : bool or None
        The verdict; None when a characteristic is at a turning point (slopes at
        round-off level).
    note : str
        Why the verdict differs from the sign of ``total``, or why it is
        undetermined ("" otherwise).

    Raises
    ------
    hcde.errors.SolverError
        If a shot of the slopes fails (a state at a boundary of the equations).
    """

    def rest(self) -> State:
        """The rest state: no voltage, no punch, the design's fluid (cached).

        Returns
        -------
        State
            The rest state (``control`` "rest"), with its stability verdict.

        Raises
        ------
        hcde.errors.NoEquilibrium
            If no equilibrium holds the design's fluid (e.g. the bottom membrane
            cannot reach the pressure the top one needs at its apex height).
        """
        if self._rest is None:
            if self._rest_guess is not None:
                r = self._rest_guess
                self._rest = rest_at_volume(self.design, self.pair, self.steps, self._total,
                                            [r.top_stretch, r.pressure_n, r.bottom_stretch],
                                            "rest state with the frozen history",
                                            self.grid_tolerance)
            else:
                self._rest, self._rest_problem, self._total = rest_state(
                    self.design, self.pair, self.steps, self.grid_tolerance)
        return self._rest

    @property
    def rest_problem(self) -> PairProblem | None:
        """The rest state's problem, with the Jacobian of its solve (None until solved)."""
        return self._rest_problem

    @property
    def total_volume(self) -> float:
        """Total fluid volume 2 V0 of the rest state, in top units: / A^3 [-]."""
        if self._total is None:
            self.rest()
        return self._total

    def voltage_branch(self, *, whole: bool = True):
        """The free actuator's branch from rest, traced by continuation (cached).

        Parameters
        ----------
        whole : bool, default True
            Trace it through the maximum voltage to its end; with ``whole=False``
            the trace stops at the limit of the stable branch, which is all that
            :meth:`max_voltage` and the states below it need.

        Returns
        -------
        hcde.actuator.branches.VoltageBranch
            The branch (normalised), its limit ``fold`` and how it ended.

        Raises
        ------
        hcde.errors.ResourceLimit
            If the trace reaches its bound on nodes.
        """
        if whole:
            if self._voltage_branch is None:
                self._voltage_branch = trace_voltage_branch(self)
            return self._voltage_branch
        if self._voltage_branch is not None:
            return self._voltage_branch
        if self._stable_branch is None:
            self._stable_branch = trace_voltage_branch(self, stop_at_limit=True)
        return self._stable_branch

    def punch_branch(self, e2: float = 0.0):
        """The punch branch at a squared normalised voltage, from first contact (cached per e2).

        Traced from first contact until the contact nears the ring or no
        equilibrium is found.

        Parameters
        ----------
        e2 : float, default 0.0
            Squared normalised voltage of the bottom membrane,
            (Phi / (H sqrt(mu/eps)))^2 [-].

        Returns
        -------
        hcde.actuator.branches.PunchBranch
            Arrays along the branch (normalised) and its located folds.

        Raises
        ------
        hcde.errors.SolverError
            If the first punched state cannot be solved.
        """
        if e2 not in self._punch_branches:
            if len(self._punch_branches) > 32:
                self._punch_branches.clear()
            self._punch_branches[e2] = trace_punch_branch(self, e2)
        return self._punch_branches[e2]

    def known_voltage_branch(self):
        """The voltage branch from rest if it has been traced (whole or up to its limit),
        else None: nothing is traced.

        Returns
        -------
        hcde.actuator.branches.VoltageBranch or None
        """
        return self._voltage_branch or self._stable_branch

    def max_voltage(self):
        """The limit of the stable branch from rest: the maximum voltage.

        Returns
        -------
        Fold or None
            The limit point; its ``kind`` is "max_voltage" (snap-through) or
            "branch_end" (the voltage rises up to where the branch ends), its
            ``si`` the voltage there [V]. None if the rest state is unstable.

        Examples
        --------
        >>> from hcde import Actuator
        >>> fold = Actuator().max_voltage()
        >>> fold.kind, round(fold.si)                 # [V]
        ('max_voltage', 3047)
        >>> round(fold.state.apical_displacement * 1e3, 2)  # [mm]
        0.84
        """
        return self.voltage_branch(whole=False).fold

    def solve_voltage_raw(self, e2: float, guess) -> State:
        """The voltage-controlled state at e2 from a guess, without the limit check.

        Parameters
        ----------
        e2 : float
            Squared normalised voltage of the bottom membrane [-].
        guess : array_like
            Start of Newton: (st, p, sb), normalised (extra entries are ignored).

        Returns
        -------
        State
            The state Newton converges to, on whichever branch; its verdict says
            whether it is stable.

        Raises
        ------
        hcde.errors.SolverError
            If Newton does not converge or a membrane fails (a subclass names why).
        """
        prob = self.voltage_problem(e2)
        pt = solve_point(prob, np.asarray(guess)[:3], f"voltage state (e2 = {e2:.6g})")
        return self.build_state(prob, pt, "voltage")

    def solve_voltage(self, e2: float, *, guess=None) -> State:
        """Equilibrium at squared normalised field e2 on the branch from rest (no punch).

        Before the branch from rest has been traced, a short ramp from rest
        gives the state when it is clearly on the stable branch; otherwise (and
        for every state near the maximum) the traced branch decides.

        Parameters
        ----------
        e2 : float
            Squared normalised voltage of the bottom membrane,
            (Phi / (H sqrt(mu/eps)))^2 [-].
        guess : array_like, optional
            Start of Newton: (st, p, sb), normalised; by default from the branch.

        Returns
        -------
        State
            The stable state at e2 (the rest state at e2 = 0).

        Raises
        ------
        hcde.errors.FoldPassed
            If e2 is above the maximum voltage of the stable branch.
        hcde.errors.NoEquilibrium
            If there is no branch from rest, or the state found is unstable.
        hcde.errors.SolverError
            If Newton fails on the branch.
        """
        return stable_voltage_state(self, e2, guess=guess)

    def free_at(self, e2: float) -> State:
        """The free state at e2 on the branch from rest (the rest state at 0).

        Parameters
        ----------
        e2 : float
            Squared normalised voltage of the bottom membrane [-].

        Returns
        -------
        State
        """
        return self.solve_voltage(e2) if e2 > 0 else self.rest()

    def solve_punch(self, e2: float = 0.0, *, B=None, height=None, force=None, contact=None,
                    guess=None) -> State:
        """Top membrane pressed by the flat punch (normalised loads), bottom at e2.

        Give exactly one of ``B``, ``height``, ``force`` and ``contact``. A punch
        that does not reach the membrane (or a zero load) gives the free state.

        Parameters
        ----------
        e2 : float, default 0.0
            Squared normalised voltage of the bottom membrane [-].
        B : float, optional
            Reference contact radius / A_top [-].
        height : float, optional
            Punch face height above the top ring plane / A_top [-].
        force : float, optional
            Punch force / (mu A H) [-].
        contact : float, optional
            Deformed contact radius b / A_top [-].
        guess : array_like, optional
            Start of Newton: (st, p, B, sb), normalised; by default from the punch
            branch.

        Returns
        -------
        State
            The punched state (``control`` "contact_radius", "displacement" or
            "force"), or the free state.

        Raises
        ------
        hcde.errors.FoldPassed
            If the load lies beyond the punch branch's fold (e.g. above the maximum
            force).
        hcde.errors.NoEquilibrium
            If the contact radius leaves (0, A).
        hcde.errors.SolverError
            If Newton fails.
        """
        return punch_state(self, e2, B=B, height=height, force=force, contact=contact,
                           guess=guess)

    def solve(self, *, voltage: float = 0.0, contact_radius: float | None = None,
              reference_contact_radius: float | None = None,
              punch_displacement: float | None = None, force: float | None = None,
              stroke: float | None = None, normalized: bool = False) -> State:
        """One equilibrium under a voltage and/or a punch load, or at a stroke.

        Loads are SI numbers, strings with units ("2.5 kV", "0.5 mm", "20 mN") or pint
        Quantities; with ``normalized=True`` plain normalised numbers. Give at most
        one punch load; without one the state is the free actuator's, on the stable
        branch from rest. A ``stroke`` alone gives the state of the voltage branch from
        rest whose apical displacement it is, the voltage found (past the maximum
        voltage that state is unstable, as its verdict says).

        Parameters
        ----------
        voltage : float or str or pint.Quantity, default 0.0
            Voltage on the bottom membrane [V] (normalised: Phi / (H sqrt(mu/eps))).
        contact_radius : float or str or pint.Quantity, optional
            Deformed radius b of the punch contact [m] (or / A), inside the ring.
        reference_contact_radius : float or str or pint.Quantity, optional
            The same in the reference state, B [m] (or / A).
        punch_displacement : float or str or pint.Quantity, optional
            Punch face below the rest apex height [m] (or / A), in [0, rest apex
            height).
        force : float or str or pint.Quantity, optional
            Punch force [N] (or / (mu A H)), >= 0.
        stroke : float or str or pint.Quantity, optional
            Apical displacement of the free actuator [m] (or / A), > 0; the voltage is
            then the unknown (give no voltage and no punch load with it).
        normalized : bool, default False
            The loads are normalised numbers instead of SI.

        Returns
        -------
        State
            The equilibrium, with its stability verdict (:attr:`State.verdict`).

        Raises
        ------
        hcde.errors.ConfigError
            If a load is of the wrong kind or out of range, or more than one punch
            load is given (:class:`~hcde.errors.UnitError` for a wrong unit).
        hcde.errors.FoldPassed
            If the voltage is above the maximum voltage (snap-through), or a punch
            load beyond the punch branch's fold.
        hcde.errors.StrokeNotReached
            If the voltage branch from rest never reaches the stroke (the message names
            the largest stroke it reaches and why).
        hcde.errors.NoEquilibrium
            If no equilibrium exists for the load.
        hcde.errors.SolverError
            If the solution fails otherwise (a subclass names why).

        Examples
        --------
        >>> from hcde import Actuator
        >>> act = Actuator()
        >>> round(act.solve(voltage="2.5 kV").apical_displacement * 1e3, 3)  # [mm]
        0.451
        >>> state = act.solve(voltage=2500.0, punch_displacement="0.5 mm")
        >>> round(state.force * 1e3, 3)                                     # [mN]
        1.373
        >>> round(act.solve(stroke="0.451 mm").voltage)                      # [V]
        2500
        """
        return solve_load(self, voltage=voltage, contact_radius=contact_radius,
                          reference_contact_radius=reference_contact_radius,
                          punch_displacement=punch_displacement, force=force, stroke=stroke,
                          normalized=normalized)

    def profiles(self, state: State, *, normalized: bool = False):
        """The fields along the reference radius of both membranes of a state.

        Parameters
        ----------
        state : State
            A state of this actuator.
        normalized : bool, default False
            Each membrane in its own normalised units (lengths / A, stresses / mu,
            field / sqrt(mu/eps)), as the kernel integrates them, instead of SI.

        Returns
        -------
        top, bottom : hcde.results.MembraneProfile
            The fields of each membrane, SI by default (lengths [m], stresses [Pa],
            field [V/m]); ``to_xarray()`` on either gives a Dataset with units.
        """
        top, bottom = self.raw_profiles(state)
        return (MembraneProfile.from_normalized("top", top, self.design.top,
                                                normalized=normalized),
                MembraneProfile.from_normalized("bottom", bottom, self.design.bottom,
                                                normalized=normalized))

    def raw_profiles(self, state: State):
        """The normalised fields of both membranes of a state, each in its own units.

        Parameters
        ----------
        state : State
            A state of this actuator.

        Returns
        -------
        top, bottom : hcde.membrane.model.Profile
            The kernel's profiles of each membrane (normalised).
        """
        return pair_profiles(state_pair(self.pair, state), state.top_stretch, state.pressure_n,
                             state.reference_contact_radius_n, state.bottom_stretch, state.e2)
