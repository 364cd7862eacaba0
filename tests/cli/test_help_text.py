"""Every command's --help is plain text: no reST roles or literals from the docstrings."""

from __future__ import annotations

import pytest

from hcde.cli import COMMANDS, main


@pytest.mark.parametrize("command", [c.replace("_", "-") for c in COMMANDS])
def test_help_has_no_rest_markup(command, capsys):
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: hcde " + command)
    for markup in (":mod:", ":func:", ":class:", ":meth:", ":data:", "``"):
        assert markup not in text, (command, markup)
