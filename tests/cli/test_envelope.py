"""``hcde envelope``: the failure map of the command line, its JSON and its files."""

import pytest

from hcde.analysis.failure import (
    KINDS,
)


def test_cli_envelope(tmp_path, capsys, act):
    import json

    import pandas as pd

    from hcde.cli import main

    argv = ["envelope", "--normalized", "--volumes", "20", "40", "--voltage-max", "0.25",
            "--points", "4", "--breakdown-field", "4.0", "--workers", "1", "--out",
            str(tmp_path), "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["volume_range_normalized"] == [20.0, 40.0]
    assert out["breakdown_field"] == pytest.approx(4.0 * act.design.bottom.field_unit)
    assert sum(out["first_modes"].values()) == 4
    frame = pd.read_csv(tmp_path / "envelope.csv")
    assert len(frame) == 16 and set(frame["mode"]) <= {"none", *KINDS}
    onsets = pd.read_csv(tmp_path / "envelope_onsets.csv")
    assert len(onsets) == 4 and (tmp_path / "envelope.png").exists()
    # the design's own column: breakdown (E_B = 4 sqrt(mu/eps)) comes before the snap-through
    assert out["design_first_failure"]["mode"] == "breakdown"
    assert main(["envelope", "--points", "1"]) == 2
