"""Material laws as frozen dataclasses.

Every law is normalised by its small-strain shear modulus mu: ``energy``
returns W_s / mu and ``derivatives`` returns (dW/dl1, dW/dl2, d2W/dl1^2,
d2W/dl1 dl2) / mu for arrays of stretches. The physical modulus lives in the
membrane design, not here, so that one law serves every modulus.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from hcde.errors import ConfigError
from hcde.materials import kernels


def _check_positive(name: str, value: float, *, upper: float = math.inf) -> None:
    if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0 or value > upper:
        bound = f"(0, {upper:g}]" if math.isfinite(upper) else "> 0"
        raise ConfigError(f"{name} must be a finite number {bound}, got {value!r}")


class Material:
    """Interface shared by every stretch energy (normalised by mu)."""

    #: name used in design files
    name: str = ""

    def parameters(self) -> np.ndarray:
        """Parameter vector for the compiled kernel.

        Returns
        -------
        numpy.ndarray
            ``[code, constants...]``: the law's integer code in the kernel's dispatch,
            then its dimensionless constants (a custom law: its ``params``).
        """
        raise NotImplementedError

    #: numba function (l1, l2, mp) -> (W1, W2, W11, W12), or the eight values of
    #: :meth:`derivatives3`; None for the built-in dispatch
    kernel_derivs: Callable | None = None

    def energy(self, l1, l2):
        """Stretch energy W_s / mu [-] at principal stretches l1, l2 [-].

        Parameters
        ----------
        l1, l2 : array_like
            Meridional and hoop stretches [-] (broadcast together).

        Returns
        -------
        numpy.ndarray
            W_s / mu [-]; NaN beyond the stretch limit.
        """
        raise NotImplementedError

    def derivatives(self, l1, l2) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The four derivatives of the stretch energy that the membrane equations need.

        Parameters
        ----------
        l1, l2 : array_like
            Meridional and hoop stretches [-] (broadcast together).

        Returns
        -------
        W1, W2, W11, W12 : numpy.ndarray
            dW/dl1, dW/dl2, d2W/dl1^2, d2W/dl1 dl2, divided by mu [-]; NaN beyond
            the stretch limit.
        """
        l1, l2 = np.broadcast_arrays(np.asarray(l1, float), np.asarray(l2, float))
        shape = l1.shape
        out = kernels.builtin_derivs_array(l1.ravel(), l2.ravel(), self.parameters())
        return tuple(out[i].reshape(shape) for i in range(4))

    def derivatives3(self, l1, l2) -> tuple[np.ndarray, ...]:
        """Derivatives up to third order of the stretch energy: what exact shot Jacobians need.

        Parameters
        ----------
        l1, l2 : array_like
            Meridional and hoop stretches [-] (broadcast together).

        Returns
        -------
        tuple of numpy.ndarray
            (W1, W2, W11, W12, W22, W111, W112, W122) / mu [-].

        Raises
        ------
        NotImplementedError
            For a custom law that gives only four derivatives.
        """
        l1, l2 = np.broadcast_arrays(np.asarray(l1, float), np.asarray(l2, float))
        shape = l1.shape
        out = kernels.builtin_derivs3_array(l1.ravel(), l2.ravel(), self.parameters())
        return tuple(out[i].reshape(shape) for i in range(8))

    def stretch_margin(self, l1, l2):
        """Distance to the stretch limit, 1 at no stretch and 0 at the limit (inf if none).

        Parameters
        ----------
        l1, l2 : array_like
            Meridional and hoop stretches [-] (broadcast together).

        Returns
        -------
        numpy.ndarray
            The margin [-] (Gent: 1 - (I - 3) / Jm); inf for a law without a limit.
        """
        return np.full(np.broadcast(np.asarray(l1), np.asarray(l2)).shape, np.inf)

    def describe(self) -> dict:
        """Design-file keys of this law (constants dimensionless).

        Returns
        -------
        dict
            ``{"material": name, constant: value, ...}``, as a design file writes it.
        """
        return {"material": self.name}


@dataclass(frozen=True)
class NeoHookean(Material):
    """Neo-Hookean law W_s = (mu/2) (l1^2 + l2^2 + l1^-2 l2^-2 - 3): the paper's law.

    It has no constants: mu lives in the membrane design.
    """

    name = "neo-hookean"

    def parameters(self):
        return np.array([kernels.NEO_HOOKEAN, 0.0])

    def energy(self, l1, l2):
        l1, l2 = np.asarray(l1, float), np.asarray(l2, float)
        return 0.5 * (l1**2 + l2**2 + (l1 * l2) ** -2 - 3.0)


@dataclass(frozen=True)
class Gent(Material):
    """Gent law W_s = -(mu Jm / 2) ln(1 - (I - 3)/Jm); locks as I - 3 -> Jm (VHB: Jm ~ 100).

    Parameters
    ----------
    jm : float, default 100.0
        Locking value of I - 3 [-], > 0.

    Raises
    ------
    hcde.errors.ConfigError
        If ``jm`` is not a finite number > 0.
    """

    jm: float = 100.0  #: locking value of I - 3 [-], > 0

    name = "gent"

    def __post_init__(self):
        _check_positive("jm", self.jm)

    def parameters(self):
        return np.array([kernels.GENT, float(self.jm)])

    def energy(self, l1, l2):
        l1, l2 = np.asarray(l1, float), np.asarray(l2, float)
        excess = l1**2 + l2**2 + (l1 * l2) ** -2 - 3.0
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(excess < self.jm, -0.5 * self.jm * np.log1p(-excess / self.jm), np.nan)

    def stretch_margin(self, l1, l2):
        l1, l2 = np.asarray(l1, float), np.asarray(l2, float)
        return 1.0 - (l1**2 + l2**2 + (l1 * l2) ** -2 - 3.0) / self.jm

    def describe(self):
        return {"material": self.name, "jm": self.jm}


@dataclass(frozen=True)
class MooneyRivlin(Material):
    """Mooney-Rivlin law W_s = C1 (I1 - 3) + C2 (I2 - 3), with mu = 2 (C1 + C2).

    Parameters
    ----------
    c2_fraction : float, default 0.1
        Share of mu carried by the second invariant, 2 C2 / mu [-], in [0, 1]: 0 is
        neo-Hookean.

    Raises
    ------
    hcde.errors.ConfigError
        If ``c2_fraction`` is not in [0, 1].
    """

    c2_fraction: float = 0.1  #: share of mu carried by the second invariant [-], in [0, 1]

    name = "mooney-rivlin"

    def __post_init__(self):
        f = self.c2_fraction
        if not isinstance(f, (int, float)) or not math.isfinite(f) or not 0.0 <= f <= 1.0:
            raise ConfigError(f"c2_fraction must be in [0, 1] (2 C2 / mu), got {f!r}")

    def parameters(self):
        return np.array([kernels.MOONEY_RIVLIN, float(self.c2_fraction)])

    def energy(self, l1, l2):
        l1, l2 = np.asarray(l1, float), np.asarray(l2, float)
        i1 = l1**2 + l2**2 + (l1 * l2) ** -2
        i2 = l1**-2 + l2**-2 + (l1 * l2) ** 2
        f = self.c2_fraction
        return 0.5 * (1.0 - f) * (i1 - 3.0) + 0.5 * f * (i2 - 3.0)

    def describe(self):
        return {"material": self.name, "c2_fraction": self.c2_fraction}


@dataclass(frozen=True)
class Ogden(Material):
    """Ogden law W_s = sum_k (2 mu_k / alpha_k^2) (l1^a_k + l2^a_k + l3^a_k - 3), sum mu_k = mu.

    One to four terms.

    Parameters
    ----------
    shares : tuple of float, default (1.0,)
        mu_k / mu [-]; they must sum to 1, so that mu is the small-strain shear
        modulus.
    exponents : tuple of float, default (2.0,)
        alpha_k [-], finite and nonzero, as many as ``shares``.

    Raises
    ------
    hcde.errors.ConfigError
        For a wrong number of terms, a zero exponent, shares that do not sum to 1, or
        a single term whose share and exponent differ in sign.
    """

    shares: tuple[float, ...] = (1.0,)  #: mu_k / mu [-], summing to 1
    exponents: tuple[float, ...] = (2.0,)  #: alpha_k [-], nonzero

    name = "ogden"

    def __post_init__(self):
        shares = tuple(float(s) for s in self.shares)
        exps = tuple(float(a) for a in self.exponents)
        object.__setattr__(self, "shares", shares)
        object.__setattr__(self, "exponents", exps)
        if not 1 <= len(shares) <= kernels.OGDEN_MAX_TERMS or len(shares) != len(exps):
            raise ConfigError(
                f"ogden needs 1 to {kernels.OGDEN_MAX_TERMS} terms, as many shares as exponents"
            )
        if not all(math.isfinite(a) and a != 0 for a in exps):
            raise ConfigError(f"ogden exponents must be finite and nonzero, got {exps}")
        if not all(math.isfinite(s) for s in shares) or abs(sum(shares) - 1.0) > 1e-9:
            raise ConfigError(f"ogden shares (mu_k / mu) must sum to 1, got {shares}")
        if any(s * a <= 0 for s, a in zip(shares, exps)) and len(shares) == 1:
            raise ConfigError("ogden share and exponent of a single term must share a sign")

    def parameters(self):
        mp = [kernels.OGDEN, float(len(self.shares))]
        for s, a in zip(self.shares, self.exponents):
            mp += [s, a]
        return np.array(mp)

    def energy(self, l1, l2):
        l1, l2 = np.asarray(l1, float), np.asarray(l2, float)
        l3 = 1.0 / (l1 * l2)
        return sum(
            2.0 * s / a**2 * (l1**a + l2**a + l3**a - 3.0) for s, a in zip(self.shares, self.exponents)
        )

    def describe(self):
        return {"material": self.name, "shares": list(self.shares), "exponents": list(self.exponents)}


@dataclass(frozen=True)
class Yeoh(Material):
    """Yeoh law W_s = (mu/2) [(I - 3) + k2 (I - 3)^2 + k3 (I - 3)^3], with mu = 2 C10.

    A published fit W = C10 (I - 3) + C20 (I - 3)^2 + C30 (I - 3)^3 is ``mu = 2 C10``,
    ``k2 = C20 / C10``, ``k3 = C30 / C10``. The membrane kernels take it as a compiled law
    of its own (:func:`hcde.materials.kernels.yeoh_derivs3`, eight values: exact shot
    Jacobians), as they take a :class:`CustomMaterial`: its kernels are compiled in each
    process (some seconds on the first solve), and a membrane of this law takes no viscous
    branches.

    Parameters
    ----------
    k2 : float, default 0.0
        C20 / C10 [-], finite.
    k3 : float, default 0.0
        C30 / C10 [-], finite; with k2 = k3 = 0 the law is neo-Hookean.

    Raises
    ------
    hcde.errors.ConfigError
        If ``k2`` or ``k3`` is not a finite number.
    """

    k2: float = 0.0  #: C20 / C10 [-]
    k3: float = 0.0  #: C30 / C10 [-]

    name = "yeoh"

    def __post_init__(self):
        for key in ("k2", "k3"):
            value = getattr(self, key)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"yeoh {key} must be a finite number, got {value!r}")
            object.__setattr__(self, key, float(value))

    @property
    def kernel_derivs(self):  # type: ignore[override]
        """The compiled law (l1, l2, mp) -> eight values that the membrane kernels call."""
        return kernels.yeoh_derivs3

    def parameters(self):
        return np.array([self.k2, self.k3])

    def derivatives(self, l1, l2):
        return self.derivatives3(l1, l2)[:4]

    def derivatives3(self, l1, l2):
        l1, l2 = np.broadcast_arrays(np.asarray(l1, float), np.asarray(l2, float))
        mp = self.parameters()
        out = np.array([kernels.yeoh_derivs3(a, b, mp) for a, b in zip(l1.ravel().tolist(),
                                                                      l2.ravel().tolist())])
        return tuple(out[:, i].reshape(l1.shape) for i in range(8))

    def energy(self, l1, l2):
        l1, l2 = np.asarray(l1, float), np.asarray(l2, float)
        x = l1**2 + l2**2 + (l1 * l2) ** -2 - 3.0
        return 0.5 * x * (1.0 + x * (self.k2 + self.k3 * x))

    def describe(self):
        return {"material": self.name, "k2": self.k2, "k3": self.k3}


@dataclass(frozen=True)
class CustomMaterial(Material):
    """A user's stretch energy, given by a numba-compiled derivative function.

    The small-strain shear modulus of the law must be 1: at rest W11 = 4 and
    W12 = 2 for any isotropic incompressible law (plane stress,
    s1 = 2 mu (2 e1 + e2)); this is checked when the material is built::

        @numba.njit
        def yeoh_derivs(l1, l2, mp): ...
        mat = CustomMaterial("yeoh", yeoh_derivs, params=(1.0, -0.01))

    Parameters
    ----------
    label : str, default "custom"
        The law's name in reports.
    derivs : callable
        ``derivs(l1, l2, mp)``, decorated with ``numba.njit``, returning the tuple
        (dW/dl1, dW/dl2, d2W/dl1^2, d2W/dl1 dl2) of W_s / mu, with ``mp`` the float
        array ``params``; NaN beyond a stretch limit. It may return eight values
        instead, adding (d2W/dl2^2, d3W/dl1^3, d3W/dl1^2 dl2, d3W/dl1 dl2^2): then
        membranes of this law get exact shot Jacobians; with four values their
        Jacobians come from finite differences.
    params : tuple of float, default ()
        The law's dimensionless constants, passed to ``derivs`` as ``mp``.
    energy_function : callable, optional
        W_s / mu as a NumPy function of (l1, l2); it serves checks and energetics.

    Raises
    ------
    hcde.errors.ConfigError
        If ``derivs`` is not a numba function, returns neither 4 nor 8 values, or the
        law is not stress-free and normalised by its shear modulus at rest.
    """

    label: str = "custom"
    # compared (by identity): two laws of one label and params but other functions differ
    derivs: Callable = field(default=None, repr=False)
    params: tuple[float, ...] = ()
    energy_function: Callable | None = field(default=None, repr=False, compare=False)

    name = "custom"

    def __post_init__(self):
        if self.derivs is None or not hasattr(self.derivs, "py_func"):
            raise ConfigError("CustomMaterial.derivs must be a numba.njit function (l1, l2, mp)")
        object.__setattr__(self, "params", tuple(float(p) for p in self.params))
        values = self.derivs(1.0, 1.0, self.parameters())
        if len(values) not in (4, 8):
            raise ConfigError(f"custom material {self.label!r}: derivs must return 4 or 8 "
                              f"values, got {len(values)}")
        w1, w2, w11, w12 = values[:4]
        if abs(w1) > 1e-9 or abs(w2) > 1e-9:
            raise ConfigError(f"custom material {self.label!r}: stresses must vanish at l1 = l2 = 1")
        # small strain, plane stress, incompressible: s1 = 2 mu (2 e1 + e2)
        if abs(w11 - 4.0) > 1e-6 or abs(w12 - 2.0) > 1e-6:
            raise ConfigError(
                f"custom material {self.label!r} must be normalised by its shear modulus "
                f"(W11 = 4 and W12 = 2 at rest, got {w11:g} and {w12:g})"
            )

    @property
    def kernel_derivs(self):  # type: ignore[override]
        """The numba function (l1, l2, mp) that the compiled kernel calls: ``derivs``."""
        return self.derivs

    def parameters(self):
        return np.array(self.params if self.params else (0.0,), dtype=float)

    def derivatives(self, l1, l2):
        l1, l2 = np.broadcast_arrays(np.asarray(l1, float), np.asarray(l2, float))
        mp = self.parameters()
        out = np.array([self.derivs(a, b, mp)[:4] for a, b in zip(l1.ravel(), l2.ravel())]).T
        return tuple(out[i].reshape(l1.shape) for i in range(4))

    @property
    def third_derivatives(self) -> bool:
        """Whether ``derivs`` returns the eight values of :meth:`derivatives3`."""
        return len(self.derivs(1.0, 1.0, self.parameters())) == 8

    def derivatives3(self, l1, l2):
        if not self.third_derivatives:
            raise NotImplementedError(f"custom material {self.label!r} gives four derivatives")
        l1, l2 = np.broadcast_arrays(np.asarray(l1, float), np.asarray(l2, float))
        mp = self.parameters()
        out = np.array([self.derivs(a, b, mp) for a, b in zip(l1.ravel(), l2.ravel())]).T
        return tuple(out[i].reshape(l1.shape) for i in range(8))

    def energy(self, l1, l2):
        if self.energy_function is None:
            raise NotImplementedError(f"custom material {self.label!r} has no energy function")
        return self.energy_function(np.asarray(l1, float), np.asarray(l2, float))

    def describe(self):
        return {"material": self.label, "params": list(self.params)}


#: Built-in laws by design-file name.
MATERIALS: dict[str, type[Material]] = {
    "neo-hookean": NeoHookean,
    "gent": Gent,
    "mooney-rivlin": MooneyRivlin,
    "ogden": Ogden,
    "yeoh": Yeoh,
}


def make_material(name: str, **constants) -> Material:
    """Build a law from its design-file name and dimensionless constants.

    Parameters
    ----------
    name : str
        A key of :data:`MATERIALS` ("neo-hookean", "gent", "mooney-rivlin",
        "ogden", "yeoh"); case, underscores and spaces do not matter.
    **constants
        The law's dimensionless constants, e.g. ``jm=100.0``.

    Returns
    -------
    Material
        The law.

    Raises
    ------
    hcde.errors.ConfigError
        For an unknown name, an unexpected constant, or a constant out of range.

    Examples
    --------
    >>> from hcde.materials import make_material
    >>> make_material("Gent", jm=97.2)
    Gent(jm=97.2)
    """
    key = str(name).strip().lower().replace("_", "-").replace(" ", "-")
    aliases = {"neohookean": "neo-hookean", "nh": "neo-hookean", "mooneyrivlin": "mooney-rivlin"}
    key = aliases.get(key, key)
    if key not in MATERIALS:
        raise ConfigError(f"material must be one of {', '.join(MATERIALS)}; got {name!r}")
    try:
        return MATERIALS[key](**constants)
    except TypeError as exc:
        raise ConfigError(f"material {key!r}: unexpected constant(s) {sorted(constants)}") from exc
