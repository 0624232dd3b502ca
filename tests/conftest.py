"""Suite-wide set-up: numba's kernels compiled once before any test starts a player; shared fixtures.

On a fresh checkout numba's cache (NUMBA_CACHE_DIR, kept in .cache/ by the Makefile)
is empty, and every player process would compile the vision and localization
kernels itself, about 15 s each on a loaded machine. One Core step here writes the
cache, so the players the tests start load their kernels from it.

Helpers that are not fixtures (a player process, a browser page) are in tests/rigs.py.
"""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session", autouse=True)
def numba_kernels_compiled() -> None:
    from player.__main__ import warm_up
    from player.core import Core
    from sim.body import SimBody
    from sim.config import SimConfig

    warm_up()  # the walk's kinematics, which a player compiles before it claims its robot
    body = SimBody(SimConfig(seed=0))
    try:
        Core(body).step()
    finally:
        body.close()


@pytest.fixture(scope="module")
def server():
    """A viser server on a free port of 127.0.0.1, shared by the tests of one module (a module may override it)."""
    from tests.rigs import viser_server  # here: viser and the station are slow to import, most tests need neither

    with viser_server() as s:
        yield s
