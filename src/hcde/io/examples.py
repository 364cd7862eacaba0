"""The example data that ship with hcde: the synthetic bench and creep files of the tutorials.

They are the files of the repository's ``examples/`` folder, installed with the package (as
pvlib and scikit-learn ship theirs), so that a tutorial runs from any folder::

    from hcde.io.data import read_data
    from hcde.io.examples import example_path

    data = read_data(example_path("synthetic_voltage_stroke.csv"))

Every file is SYNTHETIC (made by hcde from the Table 1 design with noise, so that the true
constants are known) and says so in its first comment line.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from hcde.errors import ConfigError

#: The example files and what each holds.
EXAMPLE_FILES = {
    "synthetic_voltage_stroke.csv": "free stroke against voltage (Table 1, sqrt(mu/eps) = "
                                    "1.73e7 V/m; noise 5 um)",
    "synthetic_stroke_force.csv": "blocking force against stroke (mu = 15 kPa; noise 0.5 mN)",
    "synthetic_bench.csv": "voltage, stroke and force from one design (mu = 15 kPa)",
    "synthetic_creep.csv": "creep under 2.6 kV held from t = 0, two viscous branches "
                           "(hossain2012 branches 1 and 2; noise 1 um)",
}


def example_path(name: str) -> Path:
    """The path of an example file installed with hcde.

    Parameters
    ----------
    name : str
        The file's name, a key of :data:`EXAMPLE_FILES` (e.g.
        ``"synthetic_voltage_stroke.csv"``).

    Returns
    -------
    pathlib.Path
        Where the file is, inside the installed package (read it, do not write to it).

    Raises
    ------
    hcde.errors.ConfigError
        For a name that is not an example file.

    Examples
    --------
    >>> from hcde.io.examples import example_path
    >>> example_path("synthetic_creep.csv").read_text().splitlines()[0]
    '# SYNTHETIC DATA - not measurements.'
    """
    if name not in EXAMPLE_FILES:
        raise ConfigError(f"no example file {name!r}; the example files are "
                          + ", ".join(sorted(EXAMPLE_FILES)))
    # hcde is installed as a folder (setuptools), so the resource is a file on disk
    return Path(str(resources.files("hcde").joinpath("data", name)))


__all__ = ["EXAMPLE_FILES", "example_path"]
