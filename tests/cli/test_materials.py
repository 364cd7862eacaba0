"""``hcde materials``: every named set with its source and conditions, the viscoelastic
ones with their branches."""

from __future__ import annotations

import json

import pytest

from hcde.cli import main


def test_materials_command_lists_every_set_with_source_and_conditions(capsys):
    assert main(["materials", "--json"]) == 0
    sets = {s["name"]: s for s in json.loads(capsys.readouterr().out)}
    assert set(sets) == {"vhb4910-wang2012", "vhb4910-wang2012-force", "vhb4910-hossain2012",
                         "vhb4910-wang2016", "elastosil2030-hoffstadt2018"}
    for s in sets.values():
        assert s["source"] and s["conditions"] and s["verification"]
        assert 1.0 < s["relative_permittivity"] < 10 and 1e3 < s["shear_modulus"] < 1e7
    assert main(["materials"]) == 0
    text = capsys.readouterr().out
    assert "vhb4910-wang2016: 3M VHB 4910; gent, jm = 104.6, shear_modulus = 15.36 kPa" in text
    assert ("elastosil2030-hoffstadt2018: Wacker Elastosil Film 2030 (silicone film, 100 µm); "
            "yeoh, k2 = -0.09242, k3 = 0.03652, shear_modulus = 361.4 kPa, "
            "relative_permittivity = 2.48 - 0.28 x (prestretch - 1)") in text
    # no placeholder is offered; the dropped sets are listed as dropped, with why
    assert "placeholder" not in text.lower() and "NOT FITTED" not in text
    assert "vhb4905: dropped\n" in text and "sylgard186-akbari2013: dropped\n" in text


def test_viscoelastic_sets_are_read_from_the_parameter_module(capsys):
    from hcde.materials.viscous_sets import PARAMETER_SETS

    assert main(["materials", "--json"]) == 0
    sets = {s["name"]: s for s in json.loads(capsys.readouterr().out)}
    for name, key in (("vhb4910-hossain2012", "hossain2012"), ("vhb4910-wang2016", "wang2016")):
        ps = PARAMETER_SETS[key]
        visco = sets[name]["viscoelastic"]
        assert visco["parameter_set"] == key
        assert [(b["shear_modulus"], b["relaxation_time"]) for b in visco["branches"]] == \
            [(b.shear_modulus, b.relaxation_time) for b in ps.branches]
        assert sets[name]["shear_modulus"] == ps.shear_modulus
    assert sets["vhb4910-wang2016"]["jm"] == pytest.approx(3 * (5.99**2 - 1))
    assert sets["vhb4910-wang2016"]["relative_permittivity"] == 4.8
