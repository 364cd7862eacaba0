"""The explorer's server on a free loopback port, for the tests of this folder."""

from __future__ import annotations

import threading
from contextlib import contextmanager

import pytest

from hcde import table1_design
from hcde.explore import Explorer, ExplorerServer


@contextmanager
def serving(explorer=None, **options):
    """An :class:`ExplorerServer` of ``explorer`` (Table 1 by default) serving in a thread,
    shut down and closed on exit."""
    srv = ExplorerServer(explorer or Explorer(table1_design()), 0, **options)
    thread = threading.Thread(target=srv.serve_forever, daemon=True)
    thread.start()
    try:
        yield srv
    finally:
        srv.shutdown()
        srv.server_close()
        thread.join(timeout=10)


@pytest.fixture(scope="session")
def serve():
    """``serve(explorer=None, **options)``: the context manager :func:`serving`."""
    return serving
