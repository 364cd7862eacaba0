"""The membranes of a state as VTK surfaces of revolution, to hold against a finite-element model.

Each membrane's meridian (its profile along the reference radius, SI) is turned about
the axis in ``segments`` equal steps: the points ``(r cos phi, r sin phi, z)`` [m], the top
membrane above the ring plane (z > 0), the bottom one below it (its bulge downwards,
z < 0), the ring plane at z = 0 and the axis along z. The apex (r = 0) is one point, the
first ring of cells triangles around it, the others quadrilaterals. Point data: the
fields of :data:`hcde.results.PROFILE_FIELDS` in SI (``R`` [m], ``theta`` [rad], ``l1``,
``l2``, ``s1``, ``s2``, ``sigma1``, ``sigma2`` [Pa], ``true_field`` [V/m], ...) at each
point's node of the meridian; cell data ``membrane``: 0 on the top membrane, 1 on the
bottom one. Written by meshio (``pip install "hcde[vtk]"``) in the format of the file's
suffix (``.vtu``: VTK XML unstructured grid; ``.vtk``: legacy VTK).
"""

from __future__ import annotations

import numpy as np

from hcde.errors import ConfigError
from hcde.results import PROFILE_FIELDS

#: which membrane each cell is on, as the cell data ``membrane`` says
MEMBRANE_IDS = {"top": 0, "bottom": 1}


def revolve(r, z, segments: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A meridian (r, z) [m] turned about the z axis: (points, triangles, quads, node of each point).

    Parameters
    ----------
    r, z : array_like
        The meridian from the axis (r[0] = 0, one point there) outwards [m].
    segments : int
        Steps of the turn, >= 3.

    Returns
    -------
    points : ndarray (n_points, 3)
    triangles : ndarray (segments, 3)
        Point indices of the cells around the apex.
    quads : ndarray (segments * (len(r) - 2), 4)
        Point indices of the other cells.
    node : ndarray (n_points,)
        The index of the meridian's node that each point turns from.
    """
    r, z = np.asarray(r, float), np.asarray(z, float)
    n = r.size
    phi = 2.0 * np.pi * np.arange(segments) / segments
    ring = np.column_stack([np.outer(r[1:], np.cos(phi)).ravel(),
                            np.outer(r[1:], np.sin(phi)).ravel(),
                            np.repeat(z[1:], segments)])
    points = np.vstack([[0.0, 0.0, z[0]], ring])
    node = np.concatenate([[0], np.repeat(np.arange(1, n), segments)])

    def index(i, k):  # the point of node i >= 1 at angle k
        return 1 + (i - 1) * segments + (k % segments)

    k = np.arange(segments)
    triangles = np.column_stack([np.zeros(segments, int), index(1, k), index(1, k + 1)])
    quads = np.array([[index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1)]
                      for i in range(1, n - 1) for j in range(segments)], dtype=int)
    return points, triangles, quads.reshape(-1, 4), node


def state_mesh(state, *, segments: int = 72):
    """Both membranes of a state as one :class:`meshio.Mesh` (see the module docstring).

    Parameters
    ----------
    state : hcde.State
        The state.
    segments : int, default 72
        Steps of the turn about the axis (5 degrees each), >= 3.

    Returns
    -------
    meshio.Mesh
        Points [m], triangle and quad cells, point data (the profile fields, SI) and cell
        data ``membrane``.

    Raises
    ------
    hcde.errors.ConfigError
        If ``segments`` is not an integer >= 3, or meshio is not installed.
    """
    try:
        # lazy: meshio is an optional dependency (the vtk extra), needed only to export
        import meshio
    except ImportError:
        raise ConfigError('writing VTK files needs meshio: pip install "hcde[vtk]"') from None

    if not isinstance(segments, int) or isinstance(segments, bool) or segments < 3:
        raise ConfigError(f"segments must be an integer >= 3, got {segments!r}")
    blocks, ids, data, points = [], {"triangle": [], "quad": []}, [], []
    offset = 0
    for name, profile in zip(("top", "bottom"), state.profiles()):
        sign = 1.0 if name == "top" else -1.0  # the bottom membrane's z is its depth
        pts, tri, quad, node = revolve(profile.r, sign * profile.z, segments)
        points.append(pts)
        blocks += [("triangle", tri + offset), ("quad", quad + offset)]
        ids["triangle"].append(np.full(len(tri), MEMBRANE_IDS[name]))
        ids["quad"].append(np.full(len(quad), MEMBRANE_IDS[name]))
        data.append({key: np.asarray(getattr(profile, key), float)[node]
                     for key, _, _ in PROFILE_FIELDS})
        offset += len(pts)
    point_data = {key: np.concatenate([d[key] for d in data]) for key in data[0]}
    # one cell block per kind and membrane, in the order of ``blocks``
    membrane = [ids[kind][i] for i in range(2) for kind in ("triangle", "quad")]
    return meshio.Mesh(np.vstack(points), blocks, point_data=point_data,
                       cell_data={"membrane": membrane})


def write_vtk(state, path, *, segments: int = 72) -> None:
    """Write both membranes of a state as VTK surfaces of revolution (see the module docstring).

    Parameters
    ----------
    state : hcde.State
        The state.
    path : str or os.PathLike
        The file: ``.vtu`` (VTK XML) or ``.vtk`` (legacy VTK).
    segments : int, default 72
        Steps of the turn about the axis, >= 3.

    Raises
    ------
    hcde.errors.ConfigError
        For another suffix, or a bad ``segments``.
    OSError
        If the file cannot be written.

    Examples
    --------
    >>> from hcde import Actuator
    >>> from hcde.io.vtk import write_vtk
    >>> write_vtk(Actuator().solve(voltage=2500.0), "state.vtu")  # doctest: +SKIP
    """
    suffix = str(path).lower().rpartition(".")[2]
    if suffix not in ("vtu", "vtk"):
        raise ConfigError(f"{path}: a VTK file ends in .vtu (VTK XML) or .vtk (legacy VTK)")
    state_mesh(state, segments=segments).write(str(path), file_format=suffix)


__all__ = ["MEMBRANE_IDS", "revolve", "state_mesh", "write_vtk"]
