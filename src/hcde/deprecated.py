"""Old module names of hcde that still import, with a DeprecationWarning, for one release.

The package was laid out in layers (see the CHANGELOG): modules moved, and
a few were split. Each old name in :data:`MOVED` imports as the module it became (or, for
a split module, as a module that looks its names up in the new ones, in order).
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings

#: old module -> the module(s) its names are in now, searched in order
MOVED: dict[str, tuple[str, ...]] = {
    "hcde.continuation": ("hcde.analysis.paths", "hcde.actuator.branches", "hcde.actuator.ends"),
    "hcde.stability": ("hcde.analysis.equilibria", "hcde.membrane.characteristics",
                       "hcde.solvers.curves", "hcde.actuator.rest"),
    "hcde.bifurcation": ("hcde.analysis.bifurcation", "hcde.analysis.families",
                         "hcde.membrane.characteristics"),
    "hcde.failure": ("hcde.analysis.failure",),
    "hcde.reports": ("hcde.analysis.reports",),
    "hcde.fitting_time": ("hcde.fitting.time",),
    "hcde.figures": ("hcde.plotting.figures",),
    "hcde.plotting_fit": ("hcde.plotting.fit",),
    "hcde.plotting_stability": ("hcde.plotting.stability",),
    "hcde.plotting_time": ("hcde.plotting.time",),
    "hcde.material_sets": ("hcde.materials.sets",),
    "hcde.io.units": ("hcde.units",),
    "hcde.membrane.viscous": ("hcde.membrane.history",),
    "hcde.surveys.plots": ("hcde.plotting.surveys",),
    "hcde.viscoelastic": ("hcde.time",),
    "hcde.viscoelastic.branches": ("hcde.materials.branches",),
    "hcde.viscoelastic.law": ("hcde.materials.viscous",),
    "hcde.viscoelastic.parameters": ("hcde.materials.viscous_sets",),
    "hcde.viscoelastic.history": ("hcde.materials.viscous_history",),
    "hcde.viscoelastic.grid": ("hcde.membrane.grid",),
    "hcde.viscoelastic.stepper": ("hcde.time.stepper",),
    "hcde.viscoelastic.creep": ("hcde.time.creep",),
    "hcde.viscoelastic.drive": ("hcde.time.drive",),
    "hcde.viscoelastic.loads": ("hcde.time.loads",),
    "hcde.viscoelastic.force": ("hcde.time.force",),
    "hcde.viscoelastic.checks": ("hcde.time.checks",),
    "hcde.viscoelastic.frequency": ("hcde.time.vibration",),
    "hcde.dynamics": ("hcde.time",),
    "hcde.dynamics.smallsignal": ("hcde.time.smallsignal",),
    "hcde.dynamics.fluid": ("hcde.time.fluid",),
    "hcde.dynamics.response": ("hcde.time.response",),
    "hcde.dynamics.model": ("hcde.time.oscillator",),
    "hcde.dynamics.plotting": ("hcde.plotting.frequency",),
}


def _split_module(name: str, targets: tuple[str, ...]) -> types.ModuleType:
    module = types.ModuleType(name, f"Deprecated: the names of {name} are in {', '.join(targets)}.")

    def __getattr__(attr):
        for target in targets:
            found = importlib.import_module(target)
            if hasattr(found, attr):
                return getattr(found, attr)
        raise AttributeError(f"module {name!r} has no attribute {attr!r}")

    module.__getattr__ = __getattr__
    module.__path__ = []  # a package too, so that its old submodules import
    return module


class _MovedFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds the old names of :data:`MOVED` (and nothing else)."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname in MOVED:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        targets = MOVED[spec.name]
        warnings.warn(f"{spec.name} is deprecated: import {' or '.join(targets)} instead "
                      "(the old name will be removed in a later release)", DeprecationWarning, stacklevel=2)
        if len(targets) == 1:
            return importlib.import_module(targets[0])
        return _split_module(spec.name, targets)

    def exec_module(self, module):
        pass


def install() -> None:
    """Let the old module names import (once per process)."""
    if not any(isinstance(f, _MovedFinder) for f in sys.meta_path):
        # first: the standard finder would load a moved module a second time, under its old
        # name, from the directory of the package its old parent now stands for
        sys.meta_path.insert(0, _MovedFinder())
