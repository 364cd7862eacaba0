"""Physical quantities at the boundary of hcde: parse text with units to SI, format SI to text.

Inside hcde every value is a plain SI float; units exist only where people
type or read numbers (design files, the command line, data files). A value
of a dimensional kind must carry its unit: a bare ``60.6`` for a thickness is
refused rather than guessed, because metres and micrometres differ by 1e6.

Conversions go through :class:`decimal.Decimal`, so that a decimal text such
as ``"563.53 mm^3"`` gives the float nearest to 5.6353e-7 (a float
multiplication by 1e-9 would be off by an ulp), and formatting then parsing a
value in a power-of-ten unit (mm, um, kPa, ...) gives back the same float.
"""

from __future__ import annotations

import decimal
import functools
import math
import numbers
import re
import sys
from decimal import Decimal
from typing import TYPE_CHECKING

import numpy as np

from hcde.errors import UnitError

if TYPE_CHECKING:
    import pint

#: SI unit of each kind of quantity, as pint text.
SI_UNITS: dict[str, str] = {
    "length": "m",
    "area": "m^2",
    "volume": "m^3",
    "pressure": "Pa",
    "voltage": "V",
    "force": "N",
    "field": "V/m",
    "dimensionless": "1",
    "time": "s",
    "density": "kg/m^3",
    "viscosity": "Pa*s",
    "resistance": "ohm",
}

#: unit used by :func:`format_quantity` when none is asked for
DISPLAY_UNITS: dict[str, str] = {
    "length": "mm",
    "area": "mm^2",
    "volume": "mm^3",
    "pressure": "kPa",
    "voltage": "kV",
    "force": "mN",
    "field": "V/m",
    "dimensionless": "1",
    "time": "s",
    "density": "kg/m^3",
    "viscosity": "Pa*s",
    "resistance": "MOhm",
}

# how a kind is named in messages ("expected a length", "got ... (an area)")
_KIND_WORDS: dict[str, str] = {
    "length": "a length",
    "area": "an area",
    "volume": "a volume",
    "pressure": "a pressure",
    "voltage": "a voltage",
    "force": "a force",
    "field": "an electric field",
    "dimensionless": "a pure number",
    "time": "a time",
    "density": "a mass density",
    "viscosity": "a (dynamic) viscosity",
    "resistance": "an electrical resistance",
}

# a leading number (decimal, exponent, or nan/inf) followed by an optional unit expression
_NUMBER_UNIT = re.compile(
    r"^\s*(?P<number>[+-]?(?:(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?|nan|inf(?:inity)?))"
    r"\s*(?P<unit>.*?)\s*$",
    re.IGNORECASE,
)

# a comma right after the leading number: "0,5 kV" (a decimal comma) or "1,000 V" (a
# thousands separator); pint would read the comma as a product or a tuple, silently
_COMMA_NUMBER = re.compile(r"^\s*[+-]?(?:\d+(?:\.\d*)?|\.\d+)\s*,")

# enough digits for any float to survive text and back
_CONTEXT = decimal.Context(prec=40)


@functools.lru_cache(maxsize=1)
def unit_registry() -> pint.UnitRegistry:
    """The one pint registry of hcde (built on first use: building it takes ~0.3 s)."""
    # lazy: pint costs ~0.2 s at import, and only text with units needs it
    import pint

    ureg = pint.UnitRegistry()
    # "1 MOhm", "10 kOhm": the capitalised symbol, with pint's prefixes (pint knows "ohm")
    ureg.define("Ohm = ohm")
    return ureg


def _is_quantity(value) -> bool:
    """Whether ``value`` is a pint Quantity; pint is imported only where units are read
    (its import costs ~0.3 s of every start), and a Quantity exists only once it is."""
    pint = sys.modules.get("pint")
    return pint is not None and isinstance(value, pint.Quantity)


def _check_kind(kind: str) -> None:
    if kind not in SI_UNITS:
        raise UnitError(f"unknown kind of quantity {kind!r}; use one of {', '.join(SI_UNITS)}")


# --- the common units without pint ----------------------------------------------------------
#
# Building pint's registry costs ~0.6 s, most of a warm `hcde solve`. The units people type
# at the boundary ("2 kV", "60.6 um", "kg/m^3", "Pa*s") are a prefixed symbol with a power,
# or a quotient or product of two: those are read here, to the same factor and dimension
# pint gives (tested against pint, unit by unit); anything else goes to pint.

#: base dimensions of each symbol ([length], [mass], [time], [current]) and its SI factor
_SYMBOLS: dict[str, tuple[tuple[int, int, int, int], Decimal]] = {
    "m": ((1, 0, 0, 0), Decimal(1)),
    "g": ((0, 1, 0, 0), Decimal("1e-3")),
    "s": ((0, 0, 1, 0), Decimal(1)),
    "A": ((0, 0, 0, 1), Decimal(1)),
    "Hz": ((0, 0, -1, 0), Decimal(1)),
    "N": ((1, 1, -2, 0), Decimal(1)),
    "Pa": ((-1, 1, -2, 0), Decimal(1)),
    "J": ((2, 1, -2, 0), Decimal(1)),
    "W": ((2, 1, -3, 0), Decimal(1)),
    "V": ((2, 1, -3, -1), Decimal(1)),
    "ohm": ((2, 1, -3, -2), Decimal(1)),
    "Ohm": ((2, 1, -3, -2), Decimal(1)),
    "F": ((-2, -1, 4, 2), Decimal(1)),
    "C": ((0, 0, 1, 1), Decimal(1)),
}
_PREFIXES: dict[str, Decimal] = {
    "": Decimal(1), "p": Decimal("1e-12"), "n": Decimal("1e-9"), "u": Decimal("1e-6"),
    "\u00b5": Decimal("1e-6"), "\u03bc": Decimal("1e-6"), "m": Decimal("1e-3"),
    "c": Decimal("1e-2"), "k": Decimal("1e3"), "M": Decimal("1e6"), "G": Decimal("1e9"),
}
_BASE_NAMES = ("[length]", "[mass]", "[time]", "[current]")
_FACTOR = re.compile(r"^(?P<prefix>[pnu\u00b5\u03bcmckMG]?)(?P<symbol>[A-Za-z]+)"
                     r"(?:(?:\^|\*\*)(?P<power>[+-]?\d))?$")


def _simple_factor(text: str):
    """(factor, dimension exponents) of one prefixed symbol with a power, or None."""
    match = _FACTOR.match(text)
    if match is None:
        return None
    prefix, symbol = match["prefix"], match["symbol"]
    if prefix + symbol in _SYMBOLS:  # "Pa", "mm" read as a whole symbol first: pint's order
        prefix, symbol = "", prefix + symbol
    if symbol not in _SYMBOLS:
        return None
    dims, factor = _SYMBOLS[symbol]
    power = int(match["power"] or 1)
    return (_CONTEXT.power(factor * _PREFIXES[prefix], power),
            tuple(d * power for d in dims))


def _simple_unit(text: str):
    """(SI factor, dimensionality key) of "X", "X/Y", "X*Y" or "X Y" (X, Y prefixed symbols
    with a power), or None for anything else."""
    numerator, slash, denominator = text.partition("/")
    parts = [p for p in re.split(r"(?<!\*)\s*\*\s*(?!\*)|\s+", numerator.strip()) if p]
    if not parts or len(parts) > 2 or "/" in denominator:
        return None
    factors = [_simple_factor(p) for p in parts]
    if slash:
        below = _simple_factor(denominator.strip())
        if below is None:
            return None
        factors.append((_CONTEXT.divide(1, below[0]), tuple(-d for d in below[1])))
    if any(f is None for f in factors):
        return None
    factor = Decimal(1)
    dims = [0, 0, 0, 0]
    for value, exponents in factors:
        factor = _CONTEXT.multiply(factor, value)
        dims = [a + b for a, b in zip(dims, exponents)]
    return factor, _dimension_key(dict(zip(_BASE_NAMES, dims)))


def _dimension_key(exponents) -> tuple:
    """A dimensionality as a sorted tuple of (base dimension, nonzero exponent): the same
    for pint's and for :func:`_simple_unit`'s."""
    return tuple(sorted((str(k), int(v) if float(v).is_integer() else float(v))
                        for k, v in dict(exponents).items() if v != 0))


@functools.cache
def _dimensionality(kind: str):
    if kind == "dimensionless":
        return ()
    return _unit_factor(SI_UNITS[kind])[1]


def _dimension_text(key: tuple) -> str:
    """pint's way of writing a dimensionality ("[length] ** 2 / [time]")."""
    if not key:
        return "dimensionless"
    up = [f"{k} ** {v}" if v != 1 else k for k, v in key if v > 0]
    down = [f"{k} ** {-v}" if v != -1 else k for k, v in key if v < 0]
    return " / ".join([" * ".join(up) or "1", *down])


def _kind_of(dimensionality) -> str:
    """Words naming a dimensionality ("a pressure"), for messages."""
    for kind in SI_UNITS:
        if _dimensionality(kind) == dimensionality:
            return _KIND_WORDS[kind]
    return f"dimension {_dimension_text(dimensionality)}"


@functools.lru_cache(maxsize=256)
def _unit_factor(unit_text: str) -> tuple[Decimal, tuple]:
    """(SI factor, dimensionality key) of a unit expression; raises pint's errors."""
    simple = _simple_unit(unit_text)
    if simple is not None:
        return simple
    ureg = unit_registry()
    units = ureg.parse_units(unit_text)
    factor = ureg.Quantity(1.0, units).to_base_units().magnitude
    # unit definitions are short decimals (1e-9, 0.0254, 6894.757...); 15 digits undo the
    # float rounding pint's products of prefixes introduce, e.g. (1e-3)^3 -> 1e-9 exactly
    return Decimal(f"{float(factor):.15g}"), _dimension_key(units.dimensionality)


def parse_quantity(value, kind: str, name: str, *, example_unit: str | None = None) -> float:
    """Parse a quantity of ``kind`` and return its magnitude in SI units (see :data:`SI_UNITS`).

    Parameters
    ----------
    value : str or pint.Quantity or float
        A string with a unit (``"60.6 um"``, ``"563.53 mm^3"``, ``"12.5 kPa"``,
        ``"1.73e7 V/m"``), a pint Quantity, or - for kind ``"dimensionless"`` only -
        a plain int or float (a string without unit is also accepted there).
    kind : str
        The kind of quantity: a key of :data:`SI_UNITS` ("length", "pressure", ...).
    name : str
        Prefixes every error message, e.g. ``"[top] thickness"``.
    example_unit : str, optional
        The unit suggested when the unit is missing (default: the display unit of
        the kind).

    Returns
    -------
    float
        The magnitude in the SI unit of ``kind``.

    Raises
    ------
    hcde.errors.UnitError
        A ``ValueError``, with a one-line message, for a missing unit, a unit of the
        wrong dimension, an unparseable text, or a NaN or infinite value.
    """
    _check_kind(kind)
    expected = _KIND_WORDS[kind]
    example = example_unit or DISPLAY_UNITS[kind]

    def missing_unit(text: str) -> UnitError:
        return UnitError(
            f'{name}: "{text}" has no unit; give {expected} such as "{text} {example}"'
        )

    def wrong_dimension(text: str, dimensionality) -> UnitError:
        return UnitError(f"{name}: expected {expected}, got {text!r} ({_kind_of(dimensionality)})")

    if isinstance(value, bool) or value is None:
        raise UnitError(f"{name}: expected {expected}, got {value!r}")

    if _is_quantity(value):
        magnitude = value.magnitude
        if not isinstance(magnitude, numbers.Real) or isinstance(magnitude, bool):
            raise UnitError(f"{name}: expected a scalar quantity, got {value!r}")
        text = f"{value:~}" if str(value.units) else repr(magnitude)
        try:
            factor, dimensionality = _unit_factor(str(value.units) or "dimensionless")
        except Exception as exc:  # a unit of another registry that ours does not know
            raise UnitError(f"{name}: cannot read the unit of {text!r}: {exc}") from exc
        number = float(magnitude)
        number_text = repr(number)
    elif isinstance(value, numbers.Real):
        number = float(value)
        # keep the user's spelling ("60", not "60.0") for the messages
        number_text = repr(value) if type(value) in (int, float) else repr(number)
        _require_finite(number, name, number_text)
        if kind != "dimensionless":
            raise missing_unit(number_text)
        factor, dimensionality = Decimal(1), _dimensionality("dimensionless")
        text = number_text
    elif isinstance(value, str):
        text = value.strip()
        _refuse_comma(text, name, expected, example)
        match = _NUMBER_UNIT.match(text)
        if match is None:
            raise UnitError(
                f"{name}: cannot read {value!r} as {expected}; write a number and a unit "
                f'such as "1.5 {example}"'
            )
        number_text, unit_text = match["number"], match["unit"]
        number = float(number_text)
        _require_finite(number, name, text)
        if not unit_text:
            if kind != "dimensionless":
                raise missing_unit(number_text)
            factor, dimensionality = Decimal(1), _dimensionality("dimensionless")
        else:
            try:
                factor, dimensionality = _unit_factor(unit_text)
            except Exception:
                # not a plain "number unit": let pint evaluate the whole expression
                # ("10 mm + 2 mm"); exactness is then pint's float arithmetic
                number, factor, dimensionality = _parse_expression(text, name, expected)
                number_text = repr(number)
    else:
        raise UnitError(
            f'{name}: expected {expected} such as "1.5 {example}", got '
            f"{type(value).__name__} {value!r}"
        )

    if dimensionality != _dimensionality(kind):
        raise wrong_dimension(text, dimensionality)
    _require_finite(number, name, text)
    if factor == 1:
        return number
    result = float(_CONTEXT.multiply(Decimal(number_text), factor))
    if not math.isfinite(result):
        raise UnitError(f"{name}: {text!r} overflows a float in SI units")
    return result


def _refuse_comma(text: str, name: str, expected: str, example: str) -> None:
    """A one-line error for a decimal comma or a digit-grouping comma in a number."""
    if _COMMA_NUMBER.match(text):
        decimal = re.sub(r"^(\s*[+-]?[\d.]*\d)\s*,\s*(\d)", r"\1.\2", text, count=1)
        if decimal == text:
            hint = f'write a decimal point, e.g. "1.5 {example}"'
        elif re.match(r"^\s*[+-]?\d{1,3}(,\d{3})+(?!\d)", text):  # maybe digit grouping
            grouped = re.sub(r"(?<=\d),(?=\d{3})", "", text)
            hint = f'write "{decimal}" with a decimal point, or "{grouped}" without grouping'
        else:
            hint = f'write "{decimal}" with a decimal point'
        raise UnitError(
            f"{name}: cannot read {text!r} as {expected}: a comma is not allowed in a number "
            f"({hint})"
        )


def as_si(value, dimension: str, name: str) -> float:
    """The SI float of a value given in any of the forms the Python API accepts.

    Parameters
    ----------
    value : float or str or pint.Quantity
        A plain number is taken as SI already (``2000.0`` for a voltage is 2 kV); a
        string carries its unit (``"2 kV"``, ``"0.5 mm"``); a pint Quantity is
        converted from its own unit.
    dimension : str
        The kind of quantity: a key of :data:`SI_UNITS` (``"voltage"``,
        ``"length"``, ``"force"``, ...).
    name : str
        The field, named in every error (``"voltage"``, ``"punch_displacement"``).

    Returns
    -------
    float
        The value in the SI unit of ``dimension``.

    Raises
    ------
    hcde.errors.UnitError
        A ``ValueError`` naming ``name``, for a wrong dimension, an unreadable text,
        a decimal comma, a bool or a non-finite value.

    Examples
    --------
    >>> from hcde.io import as_si
    >>> as_si("2.5 kV", "voltage", "voltage")
    2500.0
    >>> as_si(0.5e-3, "length", "punch_displacement")
    0.0005
    """
    _check_kind(dimension)
    if getattr(value, "ndim", None) == 0 and not _is_quantity(value):
        value = value.item()  # a 0-d numpy array: its number
    if isinstance(value, bool) or value is None:
        raise UnitError(f"{name}: expected {_KIND_WORDS[dimension]}, got {value!r}")
    if isinstance(value, numbers.Real):
        number = float(value)
        _require_finite(number, name, repr(value))
        return number
    if isinstance(value, str) or _is_quantity(value):
        return parse_quantity(value, dimension, name)
    if hasattr(value, "magnitude") and hasattr(value, "units"):  # a Quantity of another registry
        return parse_quantity(f"{value.magnitude!r} {value.units}", dimension, name)
    raise UnitError(
        f'{name}: expected {_KIND_WORDS[dimension]} (an SI number, a string such as '
        f'"1.5 {DISPLAY_UNITS[dimension]}" or a pint Quantity), got {type(value).__name__} '
        f"{value!r}"
    )


def as_si_array(values, dimension: str, name: str, *, normalized: bool = False):
    """A 1-D float array in SI of one value or a list of values.

    Each value is taken as :func:`as_si` takes it; a pint Quantity array
    (``ureg.Quantity([1, 2], "kV")``) works too.

    Parameters
    ----------
    values : float or str or pint.Quantity or sequence
        One value or a flat list of values.
    dimension : str
        The kind of quantity: a key of :data:`SI_UNITS`.
    name : str
        The field, named in every error as ``name[i]``.
    normalized : bool, default False
        The values are the paper's normalised numbers: plain numbers only (a unit
        would say they are not normalised).

    Returns
    -------
    numpy.ndarray
        The values as floats, SI (or normalised, as given).

    Raises
    ------
    hcde.errors.UnitError
        For a value :func:`as_si` refuses, a nested list, or a unit with
        ``normalized=True``.
    """

    if _is_quantity(values) and not isinstance(values.magnitude, numbers.Real):
        if normalized:
            raise UnitError(f"{name}: with normalized=True give plain numbers, got {values!r}")
        magnitudes = np.atleast_1d(np.asarray(values.magnitude, dtype=float)).ravel()
        unit = values.units
        items = [values._REGISTRY.Quantity(float(m), unit) for m in magnitudes]
    elif isinstance(values, (str, numbers.Real)) or _is_quantity(values) or values is None:
        items = [values]
    elif isinstance(values, (list, tuple)):
        items = list(values)
    else:
        array = np.asarray(values, dtype=object)
        if array.ndim > 1:
            raise UnitError(f"{name}: give one value or a flat list, got shape {array.shape}")
        items = list(np.atleast_1d(array))
    out = np.empty(len(items))
    for i, value in enumerate(items):
        where = f"{name}[{i}]" if len(items) > 1 else name
        if normalized:
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise UnitError(f"{where}: with normalized=True give a plain number, got "
                                f"{value!r}")
            out[i] = float(value)
            _require_finite(out[i], where, repr(value))
        else:
            out[i] = as_si(value, dimension, where)
    return out


def _require_finite(number: float, name: str, text: str) -> None:
    if not math.isfinite(number):
        raise UnitError(f"{name}: must be a finite number, got {text!r}")


def _parse_expression(text: str, name: str, expected: str):
    ureg = unit_registry()
    try:
        quantity = ureg.parse_expression(text)
    except Exception as exc:
        raise UnitError(
            f"{name}: cannot read {text!r} as {expected}: {type(exc).__name__}: {exc}"
        ) from exc
    if not isinstance(quantity, ureg.Quantity):
        quantity = ureg.Quantity(quantity)
    magnitude = quantity.magnitude
    if not isinstance(magnitude, numbers.Real) or isinstance(magnitude, bool):
        raise UnitError(f"{name}: cannot read {text!r} as {expected}")
    base = quantity.to_base_units()
    return float(base.magnitude), Decimal(1), _dimension_key(quantity.dimensionality)


def _decimal_text(value: Decimal) -> str:
    """Shortest plain text of a decimal: fixed point for moderate exponents, else 1.73e7."""
    value = value.normalize(_CONTEXT)
    if value.is_zero():
        return "0"
    sign, digits, exponent = value.as_tuple()
    adjusted = value.adjusted()
    if -5 <= adjusted < 7:
        return format(value, "f")
    mantissa = "".join(str(d) for d in digits)
    mantissa = mantissa[0] + ("." + mantissa[1:] if len(mantissa) > 1 else "")
    return f"{'-' if sign else ''}{mantissa}e{adjusted}"


#: the units of hcde's text (printed output and messages), one per kind of quantity (SI
#: stays in JSON and CSV): kind -> (unit, factor from SI)
TEXT_UNITS = {"length": ("mm", 1e3), "voltage": ("kV", 1e-3), "force": ("mN", 1e3),
              "pressure": ("Pa", 1.0), "field": ("MV/m", 1e-6), "energy": ("µJ", 1e6),
              "volume": ("mm^3", 1e9), "time": ("s", 1.0), "frequency": ("Hz", 1.0)}


def shown(value_si, kind: str, digits: int = 6) -> str:
    """An SI value in the text unit of its kind (:data:`TEXT_UNITS`), rounded to ``digits``
    significant digits: ``shown(4.5e-4, "length")`` is ``"0.45 mm"``; "none" for None.

    Examples
    --------
    >>> from hcde.units import shown
    >>> shown(3046.76, "voltage")
    '3.04676 kV'
    """
    if value_si is None:
        return "none"
    unit, factor = TEXT_UNITS[kind]
    return f"{value_si * factor:.{digits}g} {unit}"


#: the SI unit a message adds in parentheses after a value in its text unit
_SI_TEXT = {"length": "m", "voltage": "V", "force": "N", "field": "V/m", "energy": "J",
            "volume": "m^3"}


def quoted(value_si, kind: str, digits: int = 6) -> str:
    """An SI value as an error message quotes it: in the text unit of its kind, then the SI
    value in parentheses where the units differ (a user who typed "5 mm" reads "5 mm", one
    who passed 0.005 to the API finds their number too).

    Examples
    --------
    >>> from hcde.units import quoted
    >>> quoted(5e-3, "length")
    '5 mm (0.005 m)'
    >>> quoted(2.0, "time")
    '2 s'
    """
    if value_si is None:
        return "none"
    try:
        number = float(value_si)
    except (TypeError, ValueError):
        return repr(value_si)
    text = shown(number, kind, digits)
    si = _SI_TEXT.get(kind)
    if si is None or not math.isfinite(number) or number == 0.0:
        return text
    return f"{text} ({number:.{digits}g} {si})"


def shown_range(low_si: float, high_si: float, kind: str, *, low_open: bool = False,
                high_open: bool = False) -> str:
    """An allowed range in the text unit of its kind, for messages: ``[0.001 mm, 10000 mm]``;
    an infinite end is written ``inf``."""
    unit, factor = TEXT_UNITS[kind]

    def end(x):
        return "inf" if math.isinf(x) else f"{x * factor:.6g}"

    left = "(" if low_open else "["
    right = ")" if high_open or math.isinf(high_si) else "]"
    return f"{left}{end(low_si)} {unit}, {end(high_si)} {unit}{right}"


def format_quantity(value_si: float, kind: str, unit: str | None = None) -> str:
    """Text of an SI value of ``kind`` in ``unit`` (default a display unit: mm, kPa, kV, ...).

    All the digits of the float's shortest repr are kept (17 significant digits at
    most), so :func:`parse_quantity` reads the text back to the same float whenever
    the unit is a power of ten of SI, and to within 1e-15 otherwise. A
    dimensionless value is written without a unit.

    Parameters
    ----------
    value_si : float
        The value in the SI unit of ``kind``.
    kind : str
        The kind of quantity: a key of :data:`SI_UNITS`.
    unit : str, optional
        The unit to write it in (default: the display unit of the kind).

    Returns
    -------
    str
        The number and its unit, e.g. ``"1.78 mm"``.

    Raises
    ------
    hcde.errors.UnitError
        For a non-finite value or a unit of another kind.

    Examples
    --------
    >>> from hcde.io import format_quantity
    >>> format_quantity(1.78e-3, "length")
    '1.78 mm'
    """
    _check_kind(kind)
    unit = unit or DISPLAY_UNITS[kind]
    number = float(value_si)
    if not math.isfinite(number):
        raise UnitError(f"cannot format the non-finite value {value_si!r} as a quantity")
    if unit == "1":
        factor, dimensionality = Decimal(1), _dimensionality("dimensionless")
    else:
        try:
            factor, dimensionality = _unit_factor(unit)
        except Exception as exc:
            raise UnitError(f"cannot format in unit {unit!r}: {exc}") from exc
    if dimensionality != _dimensionality(kind):
        raise UnitError(
            f"cannot format {_KIND_WORDS[kind]} in {unit!r} ({_kind_of(dimensionality)})"
        )
    exact = _CONTEXT.divide(Decimal(repr(number)), factor)
    # 17 significant digits identify any float; more would only show the Decimal's noise
    shown = _CONTEXT.plus(exact) if len(exact.as_tuple().digits) <= 17 else Decimal(f"{exact:.17g}")
    text = _decimal_text(shown)
    return text if unit == "1" else f"{text} {unit}"
