"""The explorer's HTTP server: a static page and a JSON API, on the loopback interface only.

Routes (every query value is text with a unit, as on the command line; the design keys
are those of a design file, ``prestretch`` for both membranes or ``top.thickness``,
``bottom.ring_radius``, ... for one, and ``material`` / ``top.material`` /
``bottom.material`` name a material set of ``hcde materials``, with ``viscoelastic`` =
``on`` or ``off`` for its viscous branches):

``GET /``
    The page (``static/index.html``), which draws with plain JavaScript and SVG.
``GET /api/solve``
    Exactly the JSON that ``hcde solve --json`` prints for the same loads
    (``voltage``, ``punch_displacement``, ``force``, ``contact_radius``,
    ``reference_contact_radius``, ``breakdown_field``) and the design changed by the design
    keys. It is built by the functions ``hcde solve`` calls. The exit status the command
    would give is in the ``X-HCDE-Exit-Status`` header.
``GET /api/branch``
    The voltage-stroke branch of the design from rest, and its maximum voltage(s).
``GET /api/profiles``
    The state's verdict, its failure margins and both membranes' shapes (r, z) [m];
    ``limit=glassy`` gives the glassy state at t = 0+ of a viscoelastic design (which
    exists up to the glassy maximum voltage, above the relaxed one).
``GET /api/creep``
    Exactly the JSON that ``hcde creep --json`` prints for the same inputs: the query
    keys of ``/api/solve`` (``voltage``, the held step; ``breakdown_field``; design keys)
    and ``duration`` (the last output time, default ``1 h``), ``points`` (log-spaced
    output times over six decades up to it, default 24, at most 1000 here) and ``rtol``
    (the time stepper's tolerance, default ``1e-3``: loose, for a live answer; ``hcde
    creep`` defaults to 1e-5). Built by :func:`hcde.time.reports.creep_report`, the
    function ``hcde creep`` calls. Only for designs with viscous branches.
``GET /api/design``
    The design of the query as a design file (TOML, with units) that ``hcde solve``
    reads to the same state; a download (``Content-Disposition: attachment``).
``GET /api/info``
    The design of the query in SI, per membrane, with the ranges its sliders offer, its
    maximum voltages and the material sets.

Errors are JSON ``{"error": message}``: status 400 for a bad input (the one-line message
of the command line), 422 when the model finds no equilibrium, 404 for an unknown path,
405 (with ``Allow: GET, HEAD``) for any method but GET and HEAD, 503 when every
connection slot is taken. Each connection has its own thread
(:class:`ExplorerServer`, a :class:`~http.server.ThreadingHTTPServer`), so that a slow
or idle client holds one slot and never the others; the work of one request is bounded
by :data:`REQUEST_LIMITS` and :mod:`hcde.limits`, and the caches by their sizes.
"""

from __future__ import annotations

import math
import socket
import threading
from collections import OrderedDict
from dataclasses import replace
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from urllib.parse import parse_qs, quote, urlsplit

import numpy as np

from hcde import limits
from hcde.actuator import Actuator
from hcde.actuator.loads import LOAD_KINDS
from hcde.analysis import reports
from hcde.analysis.failure import margins
from hcde.analysis.paths import voltage_path
from hcde.errors import ConfigError, HCDEError
from hcde.io.config import KEY_KINDS, dump_design, override, with_material_set
from hcde.io.output import json_text
from hcde.io.timejson import time_json
from hcde.materials.sets import MATERIAL_SETS
from hcde.membrane.model import DEFAULT_STEPS
from hcde.time.creep import ViscoelasticActuator
from hcde.time.reports import creep_report
from hcde.units import parse_quantity

#: the loads of ``hcde solve`` (its option names with underscores), as the API takes them
LOAD_KEYS = tuple(LOAD_KINDS)
#: the other options of ``hcde solve`` the API takes
OPTION_KEYS = ("breakdown_field",)
#: the keys ``/api/creep`` takes beside the voltage, the options and the design keys
CREEP_KEYS = ("duration", "points", "rtol")
#: the keys that pick a material set for both membranes or one (``hcde materials``)
MATERIAL_KEYS = ("material", "top.material", "bottom.material")
#: the switch of the sets' viscous branches (``on`` or ``off``; default: as the design)
VISCOELASTIC_KEY = "viscoelastic"
#: ``/api/profiles?limit=glassy``: the glassy state at t = 0+ instead of the equilibrium
LIMIT_KEY = "limit"
#: the creep defaults of the explorer: few points and a loose tolerance answer live
#: (a few hundred milliseconds on one core, a delayed snap-through included)
CREEP_DEFAULTS = {"duration": "1 h", "points": "24", "rtol": "1e-3"}
#: the explorer's caps on one request's work, within those of :data:`hcde.limits.RANGES`:
#: a page asks for a live answer, and one request must not hold the server for minutes
REQUEST_LIMITS = {
    "points": limits.Range(1, 1_000, integer=True,
                           what="output times of one creep request (the page asks for 24)"),
    "rtol": limits.Range(1e-6, 0.5, what="the time stepper's tolerance of one creep request "
                                         "(the page asks for 1e-3; tighter ones take minutes)"),
}
#: where the server listens: the loopback interface, never an outside one
HOST = "127.0.0.1"
#: seconds a connection may wait for the client's next bytes (reading the request,
#: writing the answer) before it is closed: an idle client holds its slot no longer
SOCKET_TIMEOUT = 10.0
#: seconds a client has to send the whole request line and headers (a client that sends
#: a byte at a time is closed at this deadline, whatever its pace)
REQUEST_TIMEOUT = 20.0
#: connections served at once, each by a thread; one more is answered 503 at once
MAX_CONNECTIONS = 32
#: keys a query may hold (the page sends about 15)
MAX_QUERY_FIELDS = 64
#: designs whose actuators (each with its traced branches, a few MB) are kept
CACHE_DESIGNS = 8
#: bytes of creep answers (JSON text) kept; an answer of the most points is ~0.3 MB
CACHE_CREEP_BYTES = 16 * 2**20


class BoundedCache:
    """The last values computed by key, bounded in entries and in bytes (``size(value)``).

    A value missing is computed once: a second request for the same key waits for the
    first one's answer, while requests for other keys compute in parallel.
    """

    def __init__(self, entries: int, max_bytes: float = math.inf, size=lambda value: 0):
        self.entries, self.max_bytes, self._size = entries, max_bytes, size
        self._data: OrderedDict = OrderedDict()
        self._bytes = 0
        self._lock = threading.Lock()
        self._computing: dict = {}

    def __len__(self) -> int:
        return len(self._data)

    @property
    def nbytes(self) -> int:
        """Bytes held, as ``size`` counts them."""
        return self._bytes

    def get(self, key, compute):
        """``compute()`` for ``key``, or the value kept from the last time."""
        with self._lock:
            if key in self._data:
                self._data.move_to_end(key)
                return self._data[key]
            pending = self._computing.setdefault(key, threading.Lock())
        with pending:
            with self._lock:
                if key in self._data:
                    self._data.move_to_end(key)
                    return self._data[key]
            try:
                value = compute()
            finally:
                with self._lock:
                    self._computing.pop(key, None)
            with self._lock:
                self._data[key] = value
                self._bytes += self._size(value)
                while self._data and (len(self._data) > self.entries
                                      or self._bytes > self.max_bytes):
                    _, old = self._data.popitem(last=False)
                    self._bytes -= self._size(old)
            return value


class _Held:
    """An object kept in a cache with the lock its users hold: an actuator's caches (its
    traced branches, its last problem) are not for two threads at once."""

    def __init__(self, value):
        self.value = value
        self.lock = threading.Lock()


class Explorer:
    """The model behind the page: a base design, changed per request by design keys.

    Actuators (with their cached branches) are kept for the last few designs, so that a
    change of the voltage or the punch solves one state and a change of the design traces
    one branch; the creep answers of the last inputs are kept within a number of bytes.
    """

    def __init__(self, design, *, design_path: str | None = None,
                 cache_size: int = CACHE_DESIGNS, creep_bytes: int = CACHE_CREEP_BYTES):
        self.design = design
        self.design_path = design_path
        self.actuators = BoundedCache(cache_size)
        self.viscoelastic = BoundedCache(cache_size)
        self.creep_answers = BoundedCache(4 * cache_size, creep_bytes, len)

    # --- the request's design and loads ----------------------------------------------
    def design_for(self, query: dict[str, str]):
        """The base design with the query's material sets, viscoelastic switch and
        design-file keys set (SI from text); the loads and options are left to others."""
        design = self.design
        switch = query.get(VISCOELASTIC_KEY)
        if switch not in (None, "on", "off"):
            raise ConfigError(f"{VISCOELASTIC_KEY}: give on or off, got {switch!r}")
        branches = has_branches(design) if switch is None else switch == "on"
        for key in MATERIAL_KEYS:
            if query.get(key):
                design = with_material_set(design, key, query[key], branches=branches)
        for key, text in query.items():
            if key in LOAD_KEYS or key in OPTION_KEYS or key in MATERIAL_KEYS \
                    or key == VISCOELASTIC_KEY:
                continue
            base = key.rpartition(".")[2]
            if base not in KEY_KINDS:
                raise ConfigError(f"{key}: unknown query key; give the loads of hcde solve "
                                  f"({', '.join(LOAD_KEYS + OPTION_KEYS)}), design-file keys "
                                  f"({', '.join(KEY_KINDS)}, or top./bottom. ones), "
                                  f"{', '.join(MATERIAL_KEYS)} or {VISCOELASTIC_KEY}")
            design = override(design, key, parse_quantity(text, KEY_KINDS[base], key))
        if switch == "off" and has_branches(design):
            design = replace(design, top=replace(design.top, branches=()),
                             bottom=replace(design.bottom, branches=()))
        return design

    def _held(self, cache: BoundedCache, design, build) -> _Held:
        return cache.get(repr(design), lambda: _Held(build(design)))

    def actuator_for(self, design) -> _Held:
        """The design's :class:`~hcde.Actuator` (cached) with its lock."""
        return self._held(self.actuators, design, lambda d: Actuator(d, steps=DEFAULT_STEPS))

    def viscoelastic_for(self, design) -> _Held:
        """The design's :class:`~hcde.time.creep.ViscoelasticActuator` (cached) with its
        lock, for its glassy states."""
        return self._held(self.viscoelastic, design,
                          lambda d: ViscoelasticActuator(d, steps=DEFAULT_STEPS))

    @staticmethod
    def loads_of(query: dict[str, str]) -> dict:
        """The keyword arguments of :meth:`hcde.Actuator.solve` for the query's loads (SI)."""
        loads = {key: parse_quantity(query[key], LOAD_KINDS[key], key)
                 for key in LOAD_KEYS if query.get(key) is not None}
        if "voltage" in loads:
            limits.check("voltage", loads["voltage"])
        return loads

    @staticmethod
    def breakdown_of(query: dict[str, str]):
        """The query's breakdown field [V/m], or None."""
        text = query.get("breakdown_field")
        return None if text is None else parse_quantity(text, "field", "breakdown_field")

    @staticmethod
    def _loads_given(query) -> dict:
        loads = Explorer.loads_of(query)
        if not loads:
            raise ConfigError("solve: give voltage and/or one punch load (punch_displacement, "
                              "force, contact_radius, reference_contact_radius), or stroke")
        return loads

    # --- the answers -------------------------------------------------------------------
    def solve_json(self, query: dict[str, str]) -> tuple[str, int]:
        """(the text ``hcde solve --json`` prints, its exit status) for the query."""
        loads = self._loads_given(query)
        # a new actuator, as hcde solve builds one, so that Newton starts from the same
        # guesses and the answer agrees to the last digit
        act = Actuator(self.design_for(query), steps=DEFAULT_STEPS)
        state = act.solve(normalized=False, **loads)
        reports.check_states([state], "solve")
        report = reports.state_report(act, state, breakdown_field=self.breakdown_of(query))
        return json_text(report), reports.exit_status(state)

    @staticmethod
    def creep_inputs(query: dict[str, str]) -> dict:
        """The inputs of :func:`hcde.time.reports.creep_report` for the query, as
        ``hcde creep --json`` would take them (SI), within :data:`REQUEST_LIMITS`."""
        punch = [key for key in LOAD_KEYS if key != "voltage" and key in query]
        if punch:
            raise ConfigError(f"creep: a voltage step without a punch; drop {', '.join(punch)}")
        if "voltage" not in query:
            raise ConfigError("creep: give the step voltage (voltage)")
        values = {key: query.get(key, default) for key, default in CREEP_DEFAULTS.items()}
        points = limits.parse("time_points", values["points"], "points",
                              within=REQUEST_LIMITS["points"])
        rtol = limits.parse("rtol", values["rtol"], "rtol", within=REQUEST_LIMITS["rtol"])
        duration = limits.check("duration", parse_quantity(values["duration"], "time",
                                                           "duration"), "duration")
        times = np.geomspace(duration * 1e-6, duration, points) if points > 1 else [duration]
        return {"voltage": limits.check("voltage", parse_quantity(query["voltage"], "voltage",
                                                                  "voltage")),
                "times": np.asarray(times, float), "rtol": rtol,
                "breakdown_field": Explorer.breakdown_of(query)}

    def creep_json(self, query: dict[str, str]) -> str:
        """The text ``hcde creep --json`` prints for the query (cached per design and inputs).

        Each answer is computed on a new viscoelastic actuator, as ``hcde creep`` builds
        one, so that the two agree to the last digit; the answers of the last inputs are
        kept (:data:`CACHE_CREEP_BYTES`).
        """
        inputs = self.creep_inputs(query)
        design = self.design_for({k: v for k, v in query.items() if k not in CREEP_KEYS})
        key = (repr(design), inputs["voltage"], tuple(inputs["times"]), inputs["rtol"],
               inputs["breakdown_field"])

        def compute():
            out, _ = creep_report(design, inputs["voltage"], inputs["times"],
                                  rtol=inputs["rtol"], method="bdf2",
                                  breakdown_field=inputs["breakdown_field"])
            return json_text(time_json(out, design))  # with the twins, as hcde creep --json

        return self.creep_answers.get(key, compute)

    def branch(self, query: dict[str, str]) -> dict:
        """The voltage-stroke branch from rest (SI), with the maximum voltage (and the
        glassy one of a viscoelastic design)."""
        design = self.design_for(_design_keys(query))
        out = {"stroke": [], "voltage": [], "stable": [], "max_voltage": None,
               "max_voltage_stroke": None, "max_voltage_reason": None, "status": "ok",
               "message": "", "viscoelastic": has_branches(design), "glassy_max_voltage": None}
        if out["viscoelastic"]:
            out["glassy_max_voltage"] = self._glassy_max(design)
        held = self.actuator_for(design)
        with held.lock:
            act = held.value
            fold = act.max_voltage()
            if fold is None:
                out.update(status="no_branch", message="no voltage branch from rest")
                return out
            path = voltage_path(act, points=60, to=fold.state.voltage)
        out["stroke"] = [s.apical_displacement for s in path]
        out["voltage"] = [s.voltage for s in path]
        out["stable"] = [s.stable is True for s in path]
        out["max_voltage"] = fold.state.voltage
        out["max_voltage_stroke"] = fold.state.apical_displacement
        out["max_voltage_reason"] = fold.reason
        return out

    def _glassy_max(self, design) -> float | None:
        held = self.viscoelastic_for(design)
        with held.lock:
            fold = held.value.glassy_max_voltage()
        return None if fold is None else fold.state.voltage

    def profiles(self, query: dict[str, str]) -> dict:
        """The state, its failure margins and both membranes' shapes [m]; with
        ``limit=glassy`` the glassy state (t = 0+) of a viscoelastic design."""
        limit = query.get(LIMIT_KEY, "equilibrium")
        if limit not in ("equilibrium", "glassy"):
            raise ConfigError(f"{LIMIT_KEY}: give equilibrium or glassy, got {limit!r}")
        loads = self._loads_given(query)
        design = self.design_for({k: v for k, v in query.items() if k != LIMIT_KEY})
        if limit == "glassy":
            if not has_branches(design):
                raise ConfigError("limit=glassy: the design has no viscous branches, so its "
                                  "glassy state is its equilibrium")
            held = self.viscoelastic_for(design)
        else:
            held = self.actuator_for(design)
        breakdown = self.breakdown_of(query)
        with held.lock:
            act = held.value.glassy_actuator() if limit == "glassy" else held.value
            state = act.solve(normalized=False, **loads)
            reports.check_states([state], "solve")
            top, bottom = act.raw_profiles(state)
            ms = margins(act, state, breakdown_field=breakdown, profiles=(top, bottom))
        d = design
        return {
            "limit": limit,
            "verdict": state.verdict,
            "message": state.message,
            "stable": state.stable,
            "apical_displacement": state.apical_displacement,
            "voltage": state.voltage,
            "force": state.force,
            "pressure": state.pressure,
            "max_true_field": state.max_true_field,
            "stability": state.stability,
            "margins": [m.to_dict() for m in ms.items()],
            "top": {"r": (top.r * d.top.undeformed_radius).tolist(),
                    "z": (top.z * d.top.undeformed_radius).tolist()},
            # the bottom membrane bulges downwards: its height counts below its ring
            "bottom": {"r": (bottom.r * d.bottom.undeformed_radius).tolist(),
                       "z": (-bottom.z * d.bottom.undeformed_radius).tolist()},
            "ring_radius": max(d.top.ring_radius, d.bottom.ring_radius),
        }

    def design_toml(self, query: dict[str, str]) -> str:
        """The query's design as the text of a design file (with units), which
        ``hcde solve`` reads to the same state (:func:`hcde.io.config.dump_design`)."""
        design = self.design_for(_design_keys(query))
        text = dump_design(design)
        return ("# saved by hcde explore: hcde solve FILE.toml with the page's loads gives "
                "its state\n" + text)

    def design_info(self, query: dict[str, str] | None = None) -> dict:
        """The query's design (SI, per membrane), the ranges its sliders offer, its
        maximum voltages and the material sets (with the largest prestretch of each).

        The ranges of the membranes' own values follow the base design, so that they stay
        put as the sliders move; those that depend on other values follow the query's
        design: the rest apex height (the top ring radius), the prestretch (the stretch
        limit of the material), the voltage (the maximum voltage) and the punch (the rest
        apex height).
        """
        query = _design_keys(query or {})
        design = self.design_for(query)
        base = self.design
        held = self.actuator_for(design)
        with held.lock:
            act = held.value
            h0 = (design.apex_height if design.apex_height is not None
                  else act.rest().top_apex_height)
            fold = act.max_voltage()
        vmax = fold.state.voltage if fold is not None else None
        glassy = self._glassy_max(design) if has_branches(design) else None
        membranes, ranges = {}, {}
        for side in ("top", "bottom"):
            m, m0 = getattr(design, side), getattr(base, side)
            membranes[side] = {
                "ring_radius": m.ring_radius, "thickness": m.thickness,
                "prestretch": m.prestretch, "material": m.material.name,
                "shear_modulus": m.shear_modulus,
                "relative_permittivity": m.relative_permittivity,
                "branches": len(m.branches),
            }
            ranges[side] = {
                "ring_radius": holding([0.25 * m0.ring_radius, 4.0 * m0.ring_radius],
                                       m0.ring_radius, m.ring_radius),
                "thickness": holding([max(1e-6, 0.2 * m0.thickness), 3.0 * m0.thickness],
                                     m0.thickness, m.thickness),
                "prestretch": holding([1.5, min(6.0, max_prestretch(m.material))],
                                      m0.prestretch if m0.material == m.material else None,
                                      m.prestretch),
            }
        top_ring = design.top.ring_radius
        top_limit = vmax if glassy is None else max(vmax or 0.0, glassy)
        return {
            "name": design.name,
            "path": self.design_path,
            "identical": design.identical,
            "membranes": membranes,
            "apex_height": h0,
            "max_voltage": vmax,
            "glassy_max_voltage": glassy,
            "viscoelastic": has_branches(design),
            "base_viscoelastic": has_branches(base),
            "creep": dict(CREEP_DEFAULTS),
            "ranges": {
                **ranges,
                # the design's own apex height within, however high its file puts it
                "apex_height": holding([0.05 * top_ring, 0.6 * top_ring], h0),
                # a hair below the maximum: the slider's end stays a state, not the fold
                "voltage": [0.0, (top_limit or 0.0) * (1 - 1e-4)],
                "punch_displacement": [0.0, 0.9 * h0],
            },
            "materials": material_sets(),
        }


def holding(span: list[float], *values) -> list[float]:
    """The slider range ``span`` [low, high], widened to hold each of ``values`` (None:
    none), so that a design's own values are never moved onto the range's end.

    Parameters
    ----------
    span : list of float
        The range the slider offers by default.
    *values : float or None
        The values it must hold (the design's own).

    Returns
    -------
    list of float
        [low, high] with every value within.
    """
    low, high = span
    for v in values:
        if v is not None and math.isfinite(v):
            low, high = min(low, v), max(high, v)
    return [low, high]


def has_branches(design) -> bool:
    """Whether the design's membranes carry viscous branches (then it creeps)."""
    return bool(design.top.branches or design.bottom.branches)


#: the share of a material's stretch margin the prestretch leaves to the inflation and
#: the voltage (a Gent membrane prestretched nearer its limit stops inflating at rest)
PRESTRETCH_MARGIN = 0.3


def max_prestretch(material, *, high: float = 10.0) -> float:
    """The largest equi-biaxial prestretch the page offers for a material: where its
    stretch margin falls to :data:`PRESTRETCH_MARGIN` (``high`` for a law without a
    limit) [-]."""
    def room(lam):
        return float(material.stretch_margin(lam, lam)) - PRESTRETCH_MARGIN

    if room(high) > 0.0:
        return high
    lo, hi = 1.0, high
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if room(mid) > 0.0 else (lo, mid)
    return lo


def material_sets() -> list[dict]:
    """The named material sets the page offers: name, elastomer, law, whether it is
    viscoelastic, and its largest prestretch."""
    return [{"name": s.name, "elastomer": s.elastomer, "law": s.law,
             "shear_modulus": s.shear_modulus, "viscoelastic": s.viscoelastic is not None,
             "max_prestretch": min(6.0, max_prestretch(s.material()))}
            for s in MATERIAL_SETS.values()]


def _design_keys(query: dict[str, str]) -> dict[str, str]:
    """The query without its loads and options: what changes the design."""
    return {k: v for k, v in query.items() if k not in LOAD_KEYS and k not in OPTION_KEYS}


def _plain_query(url: str) -> dict[str, str]:
    """The query of ``url`` as {key: value}; each key once, no control characters (a
    NUL byte in a number is not a number), at most :data:`MAX_QUERY_FIELDS` keys."""
    try:
        pairs = parse_qs(urlsplit(url).query, keep_blank_values=False, strict_parsing=False,
                         errors="strict", max_num_fields=MAX_QUERY_FIELDS)
    except UnicodeDecodeError:
        raise ConfigError("query: not UTF-8 text") from None
    except ValueError:
        raise ConfigError(f"query: more than {MAX_QUERY_FIELDS} keys") from None
    out = {}
    for key, values in pairs.items():
        for text in (key, *values):
            if any(ord(c) < 32 or ord(c) == 127 for c in text):
                raise ConfigError(f"{key!r}: control characters are not allowed in a query, "
                                  f"got {text!r}")
        if len(values) != 1:
            raise ConfigError(f"{key}: given {len(values)} times; give it once")
        out[key] = values[0]
    return out


def _error_text(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _attachment(name: str) -> str:
    """A Content-Disposition header value for a design file named after the design."""
    stem = "".join(c if c.isalnum() or c in "-_." else "_" for c in name) or "design"
    return f"attachment; filename=\"{stem}.toml\"; filename*=UTF-8''{quote(stem)}.toml"


def make_handler(explorer: Explorer, *, quiet: bool = True,
                 socket_timeout: float = SOCKET_TIMEOUT,
                 request_timeout: float = REQUEST_TIMEOUT):
    """The request handler class serving ``explorer``."""
    static = resources.files("hcde.explore") / "static"

    class Handler(BaseHTTPRequestHandler):
        server_version = "hcde-explore"
        timeout = socket_timeout  # of every read and write on the connection

        def setup(self):
            super().setup()
            # the whole request line and headers by a deadline: closing the socket ends a
            # read that a slow client keeps alive byte by byte
            self._deadline = threading.Timer(request_timeout, self._cut)
            self._deadline.daemon = True
            self._deadline.start()

        def _cut(self):
            try:
                self.connection.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

        def finish(self):
            self._deadline.cancel()
            try:
                super().finish()
            except OSError:  # the client went away: nothing to flush to
                pass

        def log_message(self, format, *args):  # noqa: A002 - the base class's name
            if not quiet:
                super().log_message(format, *args)

        def _send(self, status: int, body: bytes, content_type: str, headers=()):
            self.send_response(status)
            self.send_header("Content-Type", content_type)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            for key, value in headers:
                self.send_header(key, value)
            self.end_headers()
            if self.command != "HEAD":
                self.wfile.write(body)

        def _json(self, status: int, obj, headers=()):
            self._send(status, json_text(obj).encode(), "application/json", headers)

        def do_GET(self):  # noqa: N802 - the base class's name
            self._deadline.cancel()  # the request is in: the work is bounded by its caps
            path = urlsplit(self.path).path
            try:
                if path in ("/", "/index.html"):
                    body = (static / "index.html").read_bytes()
                    return self._send(200, body, "text/html; charset=utf-8")
                if path == "/favicon.ico":
                    return self._send(204, b"", "image/x-icon")
                if not path.startswith("/api/"):
                    return self._json(404, {"error": f"{path}: not found"})
                query = _plain_query(self.path)
                if path == "/api/solve":
                    text, status = explorer.solve_json(query)
                    return self._send(200, text.encode(), "application/json",
                                      [("X-HCDE-Exit-Status", str(status))])
                if path == "/api/creep":
                    return self._send(200, explorer.creep_json(query).encode(),
                                      "application/json")
                if path == "/api/branch":
                    return self._json(200, explorer.branch(query))
                if path == "/api/profiles":
                    return self._json(200, explorer.profiles(query))
                if path == "/api/design":
                    text = explorer.design_toml(query)
                    name = explorer.design_for(_design_keys(query)).name
                    return self._send(200, text.encode(), "application/toml; charset=utf-8",
                                      [("Content-Disposition", _attachment(name))])
                if path == "/api/info":
                    return self._json(200, explorer.design_info(query))
                return self._json(404, {"error": f"{path}: not found"})
            except (ConfigError, ValueError) as exc:
                return self._json(400, {"error": _error_text(exc)})
            except HCDEError as exc:
                return self._json(422, {"error": _error_text(exc)})
            except (BrokenPipeError, ConnectionResetError, TimeoutError):
                return None
            except Exception as exc:  # a bug: a JSON answer, and the server keeps serving
                return self._json(500, {"error": f"internal error: {type(exc).__name__}: "
                                                 f"{_error_text(exc)}"})

        def _not_allowed(self):
            # every method but GET and HEAD: the JSON error of every other answer, 405
            self._deadline.cancel()
            self.close_connection = True  # a body the request may carry is not read
            self._json(405, {"error": f"{self.command}: method not allowed; the explorer "
                                      f"answers {ALLOWED_METHODS}"},
                       [("Allow", ALLOWED_METHODS), ("Connection", "close")])

        def send_error(self, code, message=None, explain=None):
            # the standard library's own errors (a method it has no do_ for, a malformed
            # request line) in the explorer's JSON, not its HTML page
            if code == 501:  # "Unsupported method": one the explorer does not answer
                return self._not_allowed()
            self._deadline.cancel()
            self.close_connection = True
            text = message or self.responses.get(code, ("error",))[0]
            return self._json(code, {"error": text}, [("Connection", "close")])

        do_POST = do_PUT = do_DELETE = do_PATCH = do_OPTIONS = do_TRACE = do_CONNECT = \
            _not_allowed

    Handler.do_HEAD = Handler.do_GET  # GET's status and headers; _send drops the body
    return Handler


#: the methods the explorer answers (the ``Allow`` header of a 405)
ALLOWED_METHODS = "GET, HEAD"


class ExplorerServer(ThreadingHTTPServer):
    """An HTTP server bound to the loopback interface, a thread per connection, at most
    :data:`MAX_CONNECTIONS` at once; ``url`` says where.

    Threads and not an event loop: the work of a request is CPU-bound numerics that would
    need a thread pool under asyncio too, the standard library serves it without another
    dependency, and an idle or slow client then holds one sleeping thread (until
    :data:`SOCKET_TIMEOUT`) and never the others.
    """

    allow_reuse_address = True
    daemon_threads = True  # a stuck client does not keep the process alive at Ctrl-C
    block_on_close = False

    def __init__(self, explorer: Explorer, port: int = 0, *, quiet: bool = True,
                 socket_timeout: float = SOCKET_TIMEOUT,
                 request_timeout: float = REQUEST_TIMEOUT,
                 max_connections: int = MAX_CONNECTIONS):
        port = limits.check("port", port, "--port")
        self.max_connections = max_connections
        self._slots = threading.BoundedSemaphore(max_connections)
        try:
            super().__init__((HOST, port), make_handler(
                explorer, quiet=quiet, socket_timeout=socket_timeout,
                request_timeout=request_timeout))
        except OSError as exc:
            raise ConfigError(f"--port {port}: cannot listen on {HOST}: "
                              f"{exc.strerror or exc}") from exc
        self.explorer = explorer

    def process_request(self, request, client_address):
        if not self._slots.acquire(blocking=False):
            # every slot taken: say so at once rather than queue behind the others
            body = json_text({"error": f"busy: {self.max_connections} connections are "
                                       "open; try again"}).encode()
            try:
                request.settimeout(1.0)
                request.sendall(b"HTTP/1.0 503 Service Unavailable\r\nContent-Type: "
                                b"application/json\r\nContent-Length: " +
                                str(len(body)).encode() + b"\r\nConnection: close\r\n\r\n" + body)
            except OSError:
                pass
            self.shutdown_request(request)
            return
        try:
            super().process_request(request, client_address)
        except BaseException:
            self._slots.release()
            raise

    def process_request_thread(self, request, client_address):
        try:
            super().process_request_thread(request, client_address)
        finally:
            self._slots.release()

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{host}:{port}/"
