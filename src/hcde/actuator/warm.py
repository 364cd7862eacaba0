"""What a first run compiles besides a law's tangent kernel, compiled in a second process.

On a cold cache a run compiles, in order, the law's values, its tangent kernel (about
half of the compile time of a first ``hcde reproduce``), its plain shot, and the
membrane's and the pair's compiled Newton iterations; none of them needs another one
compiled first. The command line (:func:`hcde.cli.run`) has
:func:`hcde.jit.compile_alongside` start ``python -m hcde.actuator.warm LAW_rk4`` as the
law's first function starts compiling: that process compiles the plain shot and the pair's
Newton into the cache while this one compiles the tangent and the membrane's Newton, then
waits for it and loads the rest. The answers do not depend on which process compiled what
(the same compiler, the same code).
"""

from __future__ import annotations

import sys

import numpy as np

from hcde.actuator import fastpair
from hcde.materials import kernels as MK
from hcde.membrane import compiled as C
from hcde.membrane import kernel as K

#: the prefix of a built-in law's tangent kernel in the cache (its qualified name)
TANGENT_PREFIX = "tangent__"
#: the law's compiled values, the first function a run compiles (before the tangent): the
#: second process starts there
VALUES_PREFIX = "values_array__"
#: the functions whose first compilation starts the second process
START_ON = (VALUES_PREFIX, TANGENT_PREFIX)


def law_code(suffix: str) -> int | None:
    """The built-in law whose kernels are cached under ``suffix`` ("neo_hookean_rk4"), or
    None (another scheme than RK4: no compiled Newton uses it)."""
    for code, (_, _, name) in MK.LAWS.items():
        if suffix == f"{name}_rk4":
            return code
    return None


def command_for(qualname: str) -> list[str] | None:
    """The command that compiles what follows a law's tangent, from the name of the law's
    first compiled function ("values_array__neo_hookean__4" or
    "tangent__neo_hookean_rk4__<stamp>"), or None for any other function."""
    if qualname.startswith(TANGENT_PREFIX):
        suffix = qualname[len(TANGENT_PREFIX):].rsplit("__", 1)[0]
    elif qualname.startswith(VALUES_PREFIX):
        suffix = qualname[len(VALUES_PREFIX):].rsplit("__", 1)[0] + "_rk4"
    else:
        return None
    if law_code(suffix) is None:
        return None
    return [sys.executable, "-m", "hcde.actuator.warm", suffix]


#: the function after whose compilation the first process waits for the second: the
#: membrane's Newton, which the first compiles itself after the tangent (the two
#: processes' shares are then about even: 7.5 and 8 s on an idle 2-core machine)
WAIT_AFTER = "free_membrane_newton__"


def compile_after_tangent(code: int) -> None:
    """Compile (or load) into the cache the law's plain shot and the pair's compiled
    Newton, for the argument types a run calls them with, in the order it needs them."""
    mp = np.array([float(code)])
    C.kernel_address(K.kernels(None, mp)["integrate"], C.INTEGRATE_ARGS)
    fastpair.precompile_newton()


def main(argv: list[str]) -> int:
    codes = [law_code(suffix) for suffix in argv]
    if not argv or None in codes:
        print(f"usage: python -m hcde.actuator.warm LAW_rk4 ...; laws: "
              f"{', '.join(name for _, _, name in MK.LAWS.values())}", file=sys.stderr)
        return 2
    for code in codes:
        compile_after_tangent(code)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
