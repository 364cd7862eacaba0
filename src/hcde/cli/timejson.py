"""The normalised twins of the time commands' JSON (:mod:`hcde.io.timejson`, which the
explorer's ``/api/creep`` uses too), re-exported for the commands."""

from __future__ import annotations

from hcde.io.timejson import TIME_NORMALIZED_UNITS, time_json

__all__ = ["TIME_NORMALIZED_UNITS", "time_json"]
