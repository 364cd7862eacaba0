"""How every benchmark prints its figures: JSON (``--json``) or an aligned table."""

from __future__ import annotations

import json


def print_results(results: dict, as_json: bool) -> None:
    """Print ``results`` (label -> number) as JSON, or one aligned line per figure."""
    if as_json:
        print(json.dumps(results, indent=2))
        return
    width = max(map(len, results))
    for key, value in results.items():
        print(f"{key:<{width}}  {value:10.4g}")
