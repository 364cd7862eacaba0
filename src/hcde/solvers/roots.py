"""Scalar root bracketing for every layer, with scipy imported on first use.

``scipy.optimize`` costs ~0.2 s at import and most commands never bracket a root (a warm
``hcde solve`` does not): the layers call :func:`brentq` from here, so none of them pays
for it at import.
"""

from __future__ import annotations


def brentq(f, a, b, **options):
    """:func:`scipy.optimize.brentq` (the same arguments and result)."""
    from scipy.optimize import brentq as scipy_brentq  # lazy: ~0.2 s at import (see the module)

    return scipy_brentq(f, a, b, **options)


__all__ = ["brentq"]
