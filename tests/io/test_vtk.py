"""The membranes as VTK surfaces of revolution: the file reads back, its points on the profiles."""

from __future__ import annotations

import numpy as np
import pytest

from hcde.cli import main
from hcde.errors import ConfigError
from hcde.io.vtk import MEMBRANE_IDS, write_vtk

meshio = pytest.importorskip("meshio", reason="the vtk extra is not installed")


def _check_surfaces(mesh, state, segments):
    """Every point of each membrane lies on its meridian, turned about the axis."""
    profiles = dict(zip(("top", "bottom"), state.profiles()))
    membrane = np.concatenate(mesh.cell_data["membrane"])
    cells = [(block.type, block.data) for block in mesh.cells]
    start = 0
    for name, profile in profiles.items():
        n = profile.r.size
        count = 1 + (n - 1) * segments  # the apex, then a ring of points per node
        pts = mesh.points[start:start + count]
        radius = np.hypot(pts[:, 0], pts[:, 1])
        sign = 1.0 if name == "top" else -1.0  # the bottom membrane bulges downwards
        node = np.concatenate([[0], np.repeat(np.arange(1, n), segments)])
        np.testing.assert_allclose(radius, profile.r[node], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(pts[:, 2], sign * profile.z[node], rtol=1e-12, atol=1e-15)
        # the point data are the profile's fields at the point's node
        np.testing.assert_allclose(mesh.point_data["true_field"][start:start + count],
                                   profile.true_field[node], rtol=1e-12)
        np.testing.assert_allclose(mesh.point_data["s1"][start:start + count], profile.s1[node],
                                   rtol=1e-12)
        start += count
    assert start == len(mesh.points)
    # segments triangles at each apex and quads around the rest, tagged by membrane
    for name, profile in profiles.items():
        ids = MEMBRANE_IDS[name]
        mine = [(kind, len(data)) for (kind, data), m in zip(cells, mesh.cell_data["membrane"])
                if np.all(m == ids)]
        assert [kind for kind, _ in mine] == ["triangle", "quad"]
        sizes = dict(mine)
        assert sizes == {"triangle": segments, "quad": segments * (profile.r.size - 2)}
    assert set(membrane) == {0, 1}


@pytest.mark.parametrize("suffix", ["vtu", "vtk"])
def test_a_free_state_reads_back_on_its_profiles(act, tmp_path, suffix):
    state = act.solve(voltage=2500.0)
    path = tmp_path / f"state.{suffix}"
    write_vtk(state, path, segments=16)
    mesh = meshio.read(path)
    _check_surfaces(mesh, state, 16)
    # the apex of the top membrane on the axis at its apex height, the clamps on the ring
    assert mesh.points[0] == pytest.approx([0.0, 0.0, state.top_apex_height], abs=1e-15)
    radius = np.hypot(mesh.points[:, 0], mesh.points[:, 1])
    assert radius.max() == pytest.approx(act.design.top.ring_radius, rel=1e-9)


def test_a_punched_state_and_the_command_line(act, tmp_path, capsys):
    state = act.solve(voltage=2000.0, force=0.01)
    path = tmp_path / "punched.vtu"
    assert main(["solve", "--voltage", "2 kV", "--force", "10 mN", "--vtk", str(path)]) == 0
    assert f"vtk                    {path}" in capsys.readouterr().out
    _check_surfaces(meshio.read(path), state, 72)
    with pytest.raises(ConfigError, match=r"\.vtu \(VTK XML\) or \.vtk"):
        write_vtk(state, tmp_path / "state.txt")
    with pytest.raises(ConfigError, match="segments must be an integer >= 3"):
        write_vtk(state, tmp_path / "state.vtu", segments=2)
