"""Session fixtures shared by every test directory: the SPH kernels compiled once, and the two
servers the tests share (``tests/servers.py`` holds what they are made of)."""

import pytest

from tests.servers import SPH, TOKEN, Server


@pytest.fixture(scope="session")
def sph_compiled():
    """Compile (or load from Numba's cache) the SPH kernels of a short run once, in this process, so
    that the workers started by the tests load them from the cache instead of compiling them
    each: the serial twins, which a run as short as the tests' takes (solver/threads.py)."""
    import cases
    import solver

    case = cases.load(SPH["case"], SPH["set"] | {"time.max_steps": 2})
    try:
        solver.run(solver.build(case), solver.MemorySink())
    except solver.SolverError:
        pass  # max_steps reached: every kernel has run


@pytest.fixture(scope="session")
def shared_server(tmp_path_factory):
    """One open server (no token, 2 workers, at most 8 000 particles) for the tests that only
    add runs of their own to it. The limit lies above the SPH tank run (~4 400 particles) and
    below the library bubble cases as shipped (9 600-12 200 particles, minutes each), so
    that the schema fuzz's plain submissions of those are refused instead of holding a worker
    while the other tests wait for theirs."""
    server = Server(tmp_path_factory.mktemp("shared") / "data", "--workers", "2", "--max-particles", "8000")
    yield server
    server.stop()


@pytest.fixture(scope="session")
def token_server(tmp_path_factory, sph_compiled):
    """A server that wants ``TOKEN`` (its client sends it), 2 workers, 3 s leases."""
    server = Server(tmp_path_factory.mktemp("token") / "data", "--workers", "2", "--lease", "3", token=TOKEN)
    yield server
    server.stop()
