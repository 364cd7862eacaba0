"""The fluid-coupled pair of membranes as one small nonlinear system.

Both membranes are integrated in their own normalised units; the top
membrane's units are the reference of the pair: pressure p (top units), the
bottom membrane feels p_b = kp p, and its volume counts kv V_b in top units.

Unknowns (any subset, by name):
    st  start stretch of the top membrane (apex stretch, or contact-disc stretch)
    p   fluid pressure, top units
    B   contact radius of the punch on the top membrane (reference, / A_top)
    sb  apex stretch of the bottom membrane
    e2  squared nominal field of the bottom membrane (its own units)
    total  total fluid volume (top units), in place of the ``volume`` target

A square system (as many equations as unknowns) is solved by Newton
(:meth:`PairProblem.solve`); with one unknown more it is a curve, traced by the
continuation engine (:func:`hcde.solvers.arclength.trace`) through
:meth:`PairProblem.curve_function`.

Equations (any subset, as many as unknowns):
    clamp_t   r_top(1) = lambda_top
    clamp_b   r_bot(1) = lambda_bot
    volume    V_top + kv V_bot = total volume (top units)
    height_t  apex (or punch face) height of the top membrane = target
    volume_t  V_top = target
    force     pi (st B)^2 p = target (force on the punch, top units mu A H)
    contact   st B = target (deformed contact radius b, / A_top)

Every evaluation returns the residuals, the Jacobian and the outputs
:data:`AUX` (with their Jacobian); the Jacobian of each membrane is that of
its discrete map (kernel.shoot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hcde.actuator.fastpair import CONVERGED as FAST_CONVERGED
from hcde.actuator.fastpair import INFO_SIZE as FAST_INFO_SIZE
from hcde.actuator.fastpair import RAMP_HISTORY, free_pair_newton, free_pair_ramp
from hcde.errors import ConfigError
from hcde.membrane import kernel as K
from hcde.membrane.compiled import COARSE_STEPS, coarse_start
from hcde.membrane.model import Membrane, Shot, design_membranes, state_profiles
from hcde.membrane.outputs import OUT
from hcde.solvers.arclength import Evaluation as CurveEvaluation
from hcde.solvers.newton import NewtonResult, newton

UNKNOWNS = ("st", "p", "B", "sb", "e2", "total")
#: outputs of every evaluation, top units: volumes A^3, heights A, force mu A H
AUX = ("top_volume", "top_apex_height", "bottom_volume", "bottom_apex_height", "force")
_NONE = np.zeros(0, dtype=np.int64)
#: the free pair's shape, which :mod:`hcde.actuator.fastpair` solves compiled
_FREE_UNKNOWNS = ("st", "p", "sb")
_FREE_EQUATIONS = ("clamp_t", "clamp_b", "volume")
#: iterations of the compiled Newton before the damped one takes over (from a close start
#: it needs one or two)
QUICK_ITERATIONS = 4
#: a fixed fluid volume above this (in A^3 of the top membrane) is met relative to
#: volume / VOLUME_SCALE_FROM: the round-off of the volume integral grows with the volume,
#: and at ~1e4 A^3 it exceeds the solvers' absolute tolerances (1e-10 to 1e-11), where
#: convergence, and the branch's ends, would be left to chance
VOLUME_SCALE_FROM = 1e3
#: the layouts of the problems set up so far, by shape (see PairProblem._layout)
_LAYOUTS: dict = {}
EQUATIONS = ("clamp_t", "clamp_b", "volume", "height_t", "volume_t", "force", "contact")


@dataclass(frozen=True)
class Pair:
    """Two membranes coupled by one incompressible fluid (normalised by the top's units)."""

    top: Membrane
    bottom: Membrane
    kp: float = 1.0  #: bottom pressure per top pressure (equal physical pressure)
    kv: float = 1.0  #: bottom volume in top units per bottom normalised volume
    ar: float = 1.0  #: bottom length unit per top length unit (A_bottom / A_top)

    @property
    def identical(self) -> bool:
        return self.top == self.bottom and self.kp == 1.0 and self.kv == 1.0


@dataclass
class SolvedPoint:
    """A solved point of a problem: unknowns and raw outputs."""

    x: np.ndarray
    top_out: np.ndarray
    bottom_out: np.ndarray
    residual: float


class Evaluation:
    """Residual, Jacobian and the raw shots at one point of a :class:`PairProblem`.

    ``top_jac`` and ``bottom_jac`` map a kernel parameter index to its column of
    d(r, z, theta, l1, V); ``aux`` and ``auxJ`` are the outputs :data:`AUX` and their
    Jacobian (rows of AUX, columns of the unknowns), computed when first read (Newton's
    iterations never read them; the continuation engine's nodes do).
    """

    __slots__ = ("F", "J", "top_out", "bottom_out", "status", "failed_membrane",
                 "top_jac", "bottom_jac", "_aux", "_outputs")

    def __init__(self, F, J, top_out, bottom_out, status, failed_membrane="",
                 top_jac=None, bottom_jac=None, outputs=None):
        self.F, self.J = F, J
        self.top_out, self.bottom_out = top_out, bottom_out
        self.status, self.failed_membrane = status, failed_membrane
        self.top_jac, self.bottom_jac = top_jac, bottom_jac
        self._outputs = outputs  # () -> (aux, auxJ), or None
        self._aux = None

    def _aux_pair(self):
        if self._aux is None:
            self._aux = self._outputs() if self._outputs is not None else (None, None)
        return self._aux

    @property
    def aux(self) -> np.ndarray | None:
        return self._aux_pair()[0]

    @property
    def auxJ(self) -> np.ndarray | None:
        return self._aux_pair()[1]


@dataclass
class PairProblem:
    """A square system over a subset of the pair's unknowns (see module docstring)."""

    pair: Pair
    unknowns: tuple[str, ...]
    equations: tuple[str, ...]
    fixed: dict = field(default_factory=dict)  #: values of the parameters that are not unknown
    targets: dict = field(default_factory=dict)  #: right-hand sides: volume, height_t, volume_t, force

    def __post_init__(self):
        B = self.fixed.get("B", 0.0)
        punched = "B" in self.unknowns or B > 0.0
        key = (self.unknowns, self.equations, punched, self.pair.kp, self.pair.kv)
        layout = _LAYOUTS.get(key)
        if layout is None:
            # a sweep sets up one problem per state: its layout is worked out once
            layout = _LAYOUTS[key] = self._layout(punched)
            if len(_LAYOUTS) > 256:
                _LAYOUTS.pop(next(iter(_LAYOUTS)))
        (self._index, self._punched, self._kind, self._needs_bottom, self._top_cols,
         self._bot_cols, self._top_want, self._bot_want, self._plan) = layout
        # where each of (st, p, B, sb, e2) sits in x (-1: fixed, with its value)
        self._positions = tuple((self._index.get(u, -1), float(self.fixed.get(u, 0.0)))
                                for u in ("st", "p", "B", "sb", "e2"))
        self._const = None if "total" in self._index else self._constants(None)
        # a volume equation with a fixed large target is solved relative to it (see
        # VOLUME_SCALE_FROM): (row, divisor), or None
        self._volume_scale = None
        for row, eq in enumerate(self.equations):
            target = self.targets.get("volume" if eq == "volume" else eq)
            if (eq in ("volume", "volume_t") and "total" not in self._index
                    and target is not None and abs(target) > VOLUME_SCALE_FROM):
                self._volume_scale = (row, abs(target) / VOLUME_SCALE_FROM)
        self._central = False
        self.last = None  # (x, Evaluation) of the latest evaluation
        self.last_jacobian = None  # the same for the latest evaluation with a Jacobian
        # where the latest solve converged at its start, the point a ramp's predictor keeps
        # for it (fastpair._free_pair_newton_impl's info[6:9]), else None
        self.kept_point = None

    def _layout(self, punched: bool) -> tuple:
        """Index of the unknowns, the kernel columns each membrane differentiates and the
        assembly plan: everything that depends on the problem's shape only."""
        if not 0 <= len(self.unknowns) - len(self.equations) <= 1:
            raise ConfigError(f"{len(self.unknowns)} unknowns but {len(self.equations)} equations "
                              "(a state needs as many, a curve one unknown more)")
        for u in self.unknowns:
            if u not in UNKNOWNS:
                raise ConfigError(f"unknown {u!r}; allowed: {UNKNOWNS}")
        for e in self.equations:
            if e not in EQUATIONS:
                raise ConfigError(f"equation {e!r}; allowed: {EQUATIONS}")
        self._index = {u: i for i, u in enumerate(self.unknowns)}
        # which kernel parameters (0 s, 1 p, 2 e2, 3 B) each membrane differentiates
        top_map = {"st": 0, "p": 1, "B": 3}
        bot_map = {"sb": 0, "p": 1, "e2": 2}
        self._top_cols = [(self._index[u], top_map[u]) for u in self.unknowns if u in top_map]
        self._bot_cols = [(self._index[u], bot_map[u]) for u in self.unknowns if u in bot_map]
        top_want = np.array([k for _, k in self._top_cols], dtype=np.int64)
        bot_want = np.array([k for _, k in self._bot_cols], dtype=np.int64)
        needs_bottom = any(e in ("clamp_b", "volume") for e in self.equations)
        return (self._index, punched, K.PUNCH if punched else K.APEX, needs_bottom,
                self._top_cols, self._bot_cols, top_want, bot_want, self._assembly_plan())

    def value(self, x: np.ndarray, name: str) -> float:
        i = self._index.get(name)
        if i is not None:
            return float(x[i])
        return float(self.fixed.get(name, 0.0))

    def state_values(self, x: np.ndarray) -> tuple[float, float, float, float, float]:
        """(st, p, B, sb, e2) at ``x``: the unknowns' values and the fixed ones'."""
        xl = x.tolist()
        return tuple(xl[i] if i >= 0 else f for i, f in self._positions)

    def evaluate(self, x: np.ndarray, *, jacobian: bool = True) -> Evaluation:
        """Residuals at x, with the Jacobian unless ``jacobian`` is False (J is then zero)."""
        pair = self.pair
        n, m = len(self.unknowns), len(self.equations)
        xl = x.tolist()
        st, p, B, sb, e2 = (xl[i] if i >= 0 else f for i, f in self._positions)
        if self._punched and not 0.0 < B < 1.0:
            return Evaluation(np.empty(m), np.zeros((m, n)), np.full(OUT.size, np.nan), None,
                              K.BAD_START, "top")
        top_want, bot_want = (self._top_want, self._bot_want) if jacobian else (_NONE, _NONE)
        top_cols, bot_cols = (self._top_cols, self._bot_cols) if jacobian else ((), ())
        top = pair.top.shot(self._kind, st, p, 0.0, B, top_want, central=self._central)
        if top.status != K.OK:
            return Evaluation(np.empty(m), np.zeros((m, n)), top.out, None, top.status, "top")
        bot = None
        if self._needs_bottom:
            if (pair.bottom is pair.top and self._kind == K.APEX and sb == st and e2 == 0.0
                    and pair.kp == 1.0 and sorted(bot_want.tolist()) == sorted(top_want.tolist())):
                # identical membranes at rest: the same shot, its columns in the bottom's order
                order = [top_want.tolist().index(k) for k in bot_want.tolist()]
                bot = Shot(top.status, top.out, top.jac[:, order])
            else:
                bot = pair.bottom.shot(K.APEX, sb, pair.kp * p, e2, 0.0, bot_want,
                                       central=self._central)
            if bot.status != K.OK:
                return Evaluation(np.empty(m), np.zeros((m, n)), top.out, bot.out, bot.status,
                                  "bottom")
        nonlinear = self._plan[4]
        const = self._const if self._const is not None else self._constants(x)
        # the linear rows from the plan, in Python floats (a 3 x 3 system: numpy's per-element
        # indexing would cost more than the arithmetic)
        Fl, Jl = self._linear_rows(const, top.out, None if bot is None else bot.out,
                                   top.jac if jacobian else None,
                                   None if bot is None or not jacobian else bot.jac)
        if jacobian:
            if "total" in self._index:
                Jl[self.equations.index("volume")][self._index["total"]] -= 1.0
        for row, eq in nonlinear:
            if eq == "force":
                b = st * B
                Fl[row] = math.pi * b * b * p - self.targets["force"]
                if jacobian:
                    for u, d in (("st", 2 * math.pi * st * B * B * p),
                                 ("B", 2 * math.pi * st * st * B * p),
                                 ("p", math.pi * b * b)):
                        if u in self._index:
                            Jl[row][self._index[u]] += d
            else:  # contact
                Fl[row] = st * B - self.targets["contact"]
                if jacobian:
                    for u, d in (("st", B), ("B", st)):
                        if u in self._index:
                            Jl[row][self._index[u]] += d
        F = np.array(Fl)
        J = np.array(Jl) if jacobian else np.zeros((m, n))
        top_jac = {k: top.jac[:, c] for c, (_, k) in enumerate(top_cols)}
        bot_jac = None
        if bot is not None:
            bot_jac = {k: bot.jac[:, c] for c, (_, k) in enumerate(bot_cols)}
        ev = Evaluation(F, J, top.out, None if bot is None else bot.out, 0, "", top_jac, bot_jac,
                        lambda: self._outputs(top, bot, st, p, B, top_cols, bot_cols, n))
        self.last = (np.array(xl), ev)
        if jacobian:
            self.last_jacobian = self.last
        return ev

    def _linear_rows(self, const, top_out, bottom_out, top_jac, bottom_jac):
        """F and J (lists of floats) of the plan's linear rows from the membranes' outputs and
        Jacobians (columns in the order of the unknowns they differentiate; None: no J)."""
        f_top, f_bot, j_top, j_bot, _ = self._plan
        tout = top_out.tolist()
        Fl = list(const)
        for row, idx, coef in f_top:
            Fl[row] += coef * tout[idx]
        if bottom_out is not None:
            bout = bottom_out.tolist()
            for row, idx, coef in f_bot:
                Fl[row] += coef * bout[idx]
        scale = self._volume_scale
        if scale is not None:
            Fl[scale[0]] /= scale[1]
        if top_jac is None:
            return Fl, None
        Jl = [[0.0] * len(self.unknowns) for _ in self.equations]
        tj = top_jac.tolist()
        for row, col, idx, c, coef in j_top:
            Jl[row][col] += coef * tj[idx][c]
        if bottom_jac is not None:
            bj = bottom_jac.tolist()
            for row, col, idx, c, coef in j_bot:
                Jl[row][col] += coef * bj[idx][c]
        if scale is not None:
            Jl[scale[0]] = [v / scale[1] for v in Jl[scale[0]]]
        return Fl, Jl

    def field_sensitivity(self, x: np.ndarray, column: np.ndarray | None = None
                          ) -> np.ndarray | None:
        """dF/de2 at x, for a problem whose field is fixed (one shot of the bottom membrane).

        With the Jacobian J at a solution, -J^-1 dF/de2 is the branch's slope dx/de2:
        the first-order predictor of the next state of a ramp in the field. None where
        the shot fails. ``column``, when given, is the bottom's d(r, z, theta, l1, V)/de2
        already at hand (the compiled Newton's last Jacobian has it): no shot.
        """
        if "e2" in self._index or not self._needs_bottom:
            raise ConfigError("field_sensitivity needs a problem with a fixed field and the "
                              "bottom membrane among its equations")
        if column is None:
            p, sb, e2 = self.value(x, "p"), self.value(x, "sb"), self.value(x, "e2")
            bot = self.pair.bottom.shot(K.APEX, sb, self.pair.kp * p, e2, 0.0, (2,))
            if not bot.ok:
                return None
            column = bot.jac[:, 0]
        dF = [0.0] * len(self.equations)
        column = column.tolist()
        for row, idx, coef in self._plan[1]:
            dF[row] += coef * column[idx]
        if self._volume_scale is not None:  # the rows as F has them
            dF[self._volume_scale[0]] /= self._volume_scale[1]
        return np.array(dF)

    def _assembly_plan(self):
        """The linear rows of F and J as (row, output, coefficient) terms of each membrane.

        F[row] = constant + sum coef * out[idx]; J[row, col] = sum coef * jac[idx, c]
        (a bottom column in p carries kp: the bottom feels kp p); the force and contact
        rows, nonlinear in the unknowns, are listed apart.
        """
        pair = self.pair
        rows_top = {"clamp_t": ((OUT.r_end, 1.0),), "volume": ((OUT.volume, 1.0),),
                    "height_t": ((OUT.z_end, -1.0),), "volume_t": ((OUT.volume, 1.0),)}
        rows_bot = {"clamp_b": ((OUT.r_end, 1.0),), "volume": ((OUT.volume, pair.kv),)}
        f_top, f_bot, j_top, j_bot, nonlinear = [], [], [], [], []
        for row, eq in enumerate(self.equations):
            if eq in ("force", "contact"):
                nonlinear.append((row, eq))
            for idx, coef in rows_top.get(eq, ()):
                f_top.append((row, idx, coef))
                j_top += [(row, col, idx, c, coef) for c, (col, _) in enumerate(self._top_cols)]
            for idx, coef in rows_bot.get(eq, ()):
                f_bot.append((row, idx, coef))
                j_bot += [(row, col, idx, c, coef * (pair.kp if k == 1 else 1.0))
                          for c, (col, k) in enumerate(self._bot_cols)]
        return f_top, f_bot, j_top, j_bot, nonlinear

    def _constants(self, x) -> list:
        """The constant part of each linear row of F (prestretches and targets)."""
        out = []
        for eq in self.equations:
            if eq == "clamp_t":
                out.append(-self.pair.top.prestretch)
            elif eq == "clamp_b":
                out.append(-self.pair.bottom.prestretch)
            elif eq == "volume":
                out.append(-(self.value(x, "total") if "total" in self._index
                             else self.targets["volume"]))
            elif eq in ("height_t", "volume_t"):
                out.append(-self.targets[eq])
            else:
                out.append(0.0)
        return out

    def _outputs(self, top, bot, st, p, B, top_cols, bot_cols, n):
        """The outputs :data:`AUX` and their Jacobian over the unknowns."""
        pair = self.pair
        aux = np.full(len(AUX), np.nan)
        A = np.zeros((len(AUX), n))
        aux[0], aux[1] = top.out[OUT.volume], -top.out[OUT.z_end]
        aux[4] = math.pi * (st * B) ** 2 * p
        for c, (col, _) in enumerate(top_cols):
            A[0, col] += top.jac[OUT.volume, c]
            A[1, col] -= top.jac[OUT.z_end, c]
        if bot is not None:
            aux[2], aux[3] = pair.kv * bot.out[OUT.volume], -pair.ar * bot.out[OUT.z_end]
            for c, (col, k) in enumerate(bot_cols):
                f = pair.kp if k == 1 else 1.0
                A[2, col] += pair.kv * bot.jac[OUT.volume, c] * f
                A[3, col] -= pair.ar * bot.jac[OUT.z_end, c] * f
        for u, d in (("st", 2 * math.pi * st * B * B * p), ("p", math.pi * (st * B) ** 2),
                     ("B", 2 * math.pi * st * st * B * p)):
            if u in self._index and top_cols:
                A[4, self._index[u]] += d
        return aux, A

    def curve_function(self):
        """``fun(x, central=False) -> arclength.Evaluation`` for the continuation engine.

        The extra of each evaluation is the pair (top_out, bottom_out) of raw
        kernel outputs, for the monitors of a branch.
        """

        def fun(x, central=False):
            x = np.asarray(x, float)
            ev = self.jacobian(x, central=True) if central else self.evaluate(x)
            if ev.status != 0:
                return CurveEvaluation(ev.status)
            return CurveEvaluation(0, ev.F, ev.J, ev.aux, ev.auxJ, (ev.top_out, ev.bottom_out))

        return fun

    def _fun(self, x):
        ev = self.evaluate(x)
        if ev.status != 0:
            return None, None, ev.status
        return ev.F, ev.J, 0

    def _residual(self, x):
        ev = self.evaluate(x, jacobian=False)
        if ev.status != 0:
            return None, ev.status
        return ev.F, 0

    def lower_bounds(self) -> np.ndarray:
        lo = {"st": 1e-3, "sb": 1e-3, "B": 1e-9, "p": -np.inf, "e2": -np.inf, "total": -np.inf}
        return np.array([lo[u] for u in self.unknowns])

    def solve(self, x0, *, tol: float = 1e-10, maxiter: int = 30, far: bool = False,
              quick: bool = True, **options) -> NewtonResult:
        """Newton from x0; ``options`` go to :func:`hcde.numerics.newton`. ``far``: x0 is a
        rough prediction (a ramp's one step from rest), which the compiled Newton first
        brings close on the coarse grid. ``quick=False``: the damped Newton alone (the
        compiled one already gave up from x0)."""
        if len(self.unknowns) != len(self.equations):
            raise ConfigError("a curve (one unknown more than equations) is traced, not solved")
        self.kept_point = None
        result = self._quick_solve(x0, tol, far) if quick else None
        if result is not None:
            return result
        max_step = np.array([{"st": 0.5, "sb": 0.5, "B": 0.1, "p": np.inf, "e2": 0.05,
                              "total": np.inf}[u]
                             for u in self.unknowns])
        return newton(self._fun, x0, tol=tol, maxiter=maxiter, lower=self.lower_bounds(),
                      max_step=max_step, residual=self._residual, **options)

    def _quick_solve(self, x0, tol: float, far: bool = False) -> NewtonResult | None:
        """The free pair's Newton compiled (:mod:`hcde.actuator.fastpair`) from a close start,
        or None: another problem, membranes without compiled exact shots, or a start that
        does not converge quickly and monotonically (the damped Newton then starts over).
        From a ``far`` start it runs on the coarse grid first (:data:`COARSE_STEPS` steps),
        whose answer starts the default grid's: one iteration there instead of three."""
        fn = self._free_compiled(free_pair_newton)
        if fn is None:
            return None
        pair = self.pair
        x = np.array(x0, dtype=float)
        if x.shape != (3,) or not all(map(math.isfinite, x.tolist())):
            return None
        out_t, out_b = np.empty(K.N_OUT), np.empty(K.N_OUT)
        jac_t, jac_b = np.zeros((5, 2)), np.zeros((5, 3))  # the bottom's: s, p, e2
        info = np.empty(FAST_INFO_SIZE)
        lam_t, lam_b, kp, kv, total, vscale, same = self._compiled_constants()
        args = (lam_t, lam_b, kp, kv, total, vscale, self._positions[4][1], same, True)
        mp_t, mp_b = pair.top.kernel_parameters, pair.bottom.kernel_parameters
        def run(coarse, x, tol):
            n_t, n_b = (COARSE_STEPS, COARSE_STEPS) if coarse else (pair.top.steps,
                                                                    pair.bottom.steps)
            fn(mp_t, mp_b, n_t, n_b, *args, x, tol, QUICK_ITERATIONS, out_t, out_b, jac_t,
               jac_b, info)
            return info[0] == FAST_CONVERGED

        x = coarse_start(run, x, min(pair.top.steps, pair.bottom.steps), far)
        if not run(False, x, tol):
            return None
        if info[1] == 0:  # converged at its start: a ramp's predictor keeps a closer point
            self.kept_point = info[6:9].copy()
        # the evaluations the damped Newton would leave behind: at the answer, and at the
        # point of the last Jacobian (the slopes of the verdict, the branch's tangent)
        x_j = info[3:6].copy()
        # the bottom's columns in the order of its unknowns (p, sb): the compiled shot took (s, p)
        Fl, Jl = self._linear_rows(self._const, out_t, out_b, jac_t, jac_b[:, 1::-1])
        F, J = np.array(Fl), np.array(Jl)
        at_x = x_j.tolist() == x.tolist()
        jac_ev = Evaluation(F if at_x else np.full(3, np.nan), J, out_t if at_x else None,
                            out_b if at_x else None, 0, "",
                            *_compiled_columns(jac_t, jac_b, field_column=True))
        ev = Evaluation(F, np.zeros((3, 3)), out_t, out_b, 0, "")
        self.last = (x.copy(), ev)
        self.last_jacobian = (x_j, jac_ev)
        return NewtonResult(x, True, float(info[2]), int(info[1]), "converged", J)

    def _free_compiled(self, lookup):
        """``lookup(top, bottom)``, a compiled iteration of the free pair for this problem's
        membranes, or None: another problem, or membranes without compiled exact shots."""
        if self.unknowns != _FREE_UNKNOWNS or self.equations != _FREE_EQUATIONS or self._punched:
            return None
        return lookup(self.pair.top, self.pair.bottom)

    def _compiled_constants(self) -> tuple:
        """(lam_t, lam_b, kp, kv, total volume, its scale, same) for the compiled iterations."""
        pair = self.pair
        return (pair.top.prestretch, pair.bottom.prestretch, pair.kp, pair.kv,
                self.targets["volume"],
                1.0 if self._volume_scale is None else self._volume_scale[1],
                pair.top is pair.bottom and pair.kp == 1.0)

    def quick_ramp(self, levels, done, h0: float, d_last: float, tol: float = 1e-10):
        """The free pair at each squared field of ``levels`` in turn, compiled
        (:func:`hcde.actuator.fastpair.free_pair_ramp`), or None where there is no compiled
        iteration (another problem, membranes without compiled exact shots).

        ``done`` holds the last (e2, x) solutions (up to
        :data:`~hcde.actuator.fastpair.RAMP_HISTORY`) the predictor starts from;
        ``h0`` and ``d_last`` are the ramp's rest apex height and last stroke. Returns
        (count, ended, arrays): the levels solved, how the ramp ended (RAMP_DONE,
        RAMP_HANDOVER or RAMP_STOP at level ``count``) and a dict of per-level rows
        ``x``, ``guess`` (the prediction), ``top_out``, ``bottom_out``, ``top_jac``,
        ``bottom_jac``, ``info``, ``kept`` (the point its predictor keeps for the level).
        """
        fn = self._free_compiled(free_pair_ramp)
        if fn is None:
            return None
        pair = self.pair
        n = len(levels)
        rows = {"x": np.empty((n, 3)), "guess": np.empty((n, 3)), "top_out": np.empty((n, K.N_OUT)),
                "bottom_out": np.empty((n, K.N_OUT)), "top_jac": np.zeros((n, 5, 2)),
                "bottom_jac": np.zeros((n, 5, 3)), "info": np.empty((n, FAST_INFO_SIZE))}
        done_e, done_x, n_done = ramp_arrays(done)
        ended = np.zeros(1, dtype=np.int64)
        lam_t, lam_b, kp, kv, total, vscale, same = self._compiled_constants()
        count = fn(pair.top.kernel_parameters, pair.bottom.kernel_parameters, pair.top.steps,
                   pair.bottom.steps, lam_t, lam_b, kp, kv, total, vscale, same,
                   np.asarray(levels, dtype=float), done_e, done_x, n_done, tol,
                   QUICK_ITERATIONS, h0, d_last, rows["x"], rows["guess"], rows["top_out"],
                   rows["bottom_out"], rows["top_jac"], rows["bottom_jac"], rows["info"], ended)
        rows["kept"] = rows["info"][:, 6:9]
        return int(count), int(ended[0]), rows

    def adopt_jacobian(self, x_j: np.ndarray, top_jac: np.ndarray, bottom_jac: np.ndarray):
        """Take the compiled iteration's last Jacobians (at ``x_j``) as this problem's
        ``last_jacobian``, for the verdict of a state solved elsewhere (a compiled ramp)."""
        # the ramp takes no field column; no F, J (what needs them evaluates anew)
        self.last_jacobian = (x_j, Evaluation(
            None, None, None, None, 0, "", *_compiled_columns(top_jac, bottom_jac, False)))

    def jacobian(self, x: np.ndarray, *, central: bool = True) -> Evaluation:
        """Evaluation at x with (by default) central-difference Jacobians (error ~1e-10)."""
        self._central = central
        try:
            return self.evaluate(x)
        finally:
            self._central = False


def _compiled_columns(jac_t, jac_b, field_column: bool):
    """The compiled iteration's Jacobians as an Evaluation's maps, kernel parameter ->
    column: the top's (s, p), the bottom's (p, s, and e2 with ``field_column``)."""
    bottom = {1: jac_b[:, 1], 0: jac_b[:, 0]}
    if field_column:
        bottom[2] = jac_b[:, 2]
    return {0: jac_t[:, 0], 1: jac_t[:, 1]}, bottom


def ramp_arrays(done):
    """(e2s, xs, count) of a ramp's last solutions ``done`` [(e2, x)] (up to
    :data:`~hcde.actuator.fastpair.RAMP_HISTORY`), as
    :func:`hcde.actuator.fastpair.ramp_prediction` takes them."""
    done_e, done_x = np.zeros(RAMP_HISTORY), np.zeros((RAMP_HISTORY, 3))
    for i, (e, x) in enumerate(done[-RAMP_HISTORY:]):
        done_e[i], done_x[i] = e, x
    return done_e, done_x, min(len(done), RAMP_HISTORY)


def build_pair(design, steps: int) -> Pair:
    """The normalised pair of a design: both membranes, in the top membrane's units."""
    top, bottom = design_membranes(design, steps)
    return Pair(top, bottom,
                kp=design.top.pressure_unit / design.bottom.pressure_unit,
                kv=design.bottom.volume_unit / design.top.volume_unit,
                ar=design.bottom.length_unit / design.top.length_unit)


def pair_profiles(pair: Pair, st: float, p: float, B: float, sb: float, e2: float):
    """(top, bottom) normalised profiles (own units each) of a solved state of the pair."""
    return state_profiles(pair.top, pair.bottom, pair.kp, st, p, B, sb, e2)
