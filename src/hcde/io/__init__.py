"""Input and output at the boundary of hcde: design files, data files, what is printed.

Everything inside hcde is SI; :mod:`hcde.units` turns text such as ``"60.6 um"`` into
SI floats and back, :mod:`hcde.io.config` reads and writes actuator designs as TOML
files with units, :mod:`hcde.io.data` reads and writes data tables, and
:mod:`hcde.io.output` prints JSON and progress, and :mod:`hcde.io.examples` finds the example
data installed with the package. The names below are imported on first
use.
"""

from hcde.lazy import lazy_names

_EXPORTS = {
    **dict.fromkeys(("KEY_KINDS", "design_from_dict", "design_to_dict", "dump_design",
                     "load_design", "loads_design", "override"), "hcde.io.config"),
    **dict.fromkeys(("EXAMPLE_FILES", "example_path"), "hcde.io.examples"),
    **dict.fromkeys(("SI_UNITS", "as_si", "as_si_array", "format_quantity", "parse_quantity",
                     "unit_registry"), "hcde.units"),
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_names(__name__, _EXPORTS, globals())
