"""How a worker ends a job: the solver's verdict fails it at once, an infrastructure failure
queues it again, and a cancel in a phase that does not poll acts even when its first raise is
dropped inside a callback from C."""

import ctypes
import ctypes.util
import threading
import time

import pytest

import cases
import store
from service.jobs import JobTable
from service.runner import COMPILING, CancelRequested
from service.settings import Settings
from service.worker import POLL_S, Lease, run_claimed, work
from tests.servers import QUICK, SPH


def test_blow_up_fails_at_once_with_the_solvers_message(tmp_path, sph_compiled):
    settings = Settings(data=tmp_path)
    table = JobTable(settings.db)
    case = cases.load(SPH["case"], SPH["set"] | {"time.max_steps": 3})
    job, _ = table.submit(case.model_dump(mode="json"), cases.case_hash(case))
    work(settings, once=True)
    failed = table.get(job.id)
    assert failed.status == "failed" and failed.attempts == 1, failed
    assert "time.max_steps = 3" in failed.message
    run = store.open_run(settings.run_dir(job.id))  # what it wrote before failing is kept
    assert run.attrs["status"] == "failed" and run.diagnostics.sizes["time"] > 0


def test_infrastructure_failure_is_retried(tmp_path):
    settings = Settings(data=tmp_path)
    table = JobTable(settings.db)
    case = cases.load(QUICK["case"], QUICK["set"])
    job, _ = table.submit(case.model_dump(mode="json"), cases.case_hash(case))
    (tmp_path / "runs").write_text("not a folder")  # the store cannot be created
    run_claimed(table, settings, table.claim("w", 10), "w", threading.Event())
    again = table.get(job.id)
    assert again.status == "accepted" and "infrastructure failure" in again.message
    (tmp_path / "runs").unlink()  # repaired: the next worker runs it
    work(settings, once=True)
    done = table.get(job.id)
    assert done.status == "successful" and done.attempts == 2


def test_a_cancel_dropped_in_a_callback_from_c_is_raised_again(tmp_path):
    """As llvmlite's object cache does while Numba compiles, libc's qsort calls back into Python:
    the cancel's signal arrives during the callback, whose raise the interpreter drops. The
    cancel must still end the phase, within a second."""
    table = JobTable(tmp_path / "jobs.sqlite")
    case = cases.load(QUICK["case"], QUICK["set"])
    table.submit(case.model_dump(mode="json"), cases.case_hash(case))
    lease = Lease(table, table.claim("w", 10), "w", 10, threading.Event())
    dropped = []
    compare = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p)

    @compare
    def slow_compare(a, b):
        if not dropped:  # the first call waits in Python for the lease thread's signal
            dropped.append(True)
            time.sleep(3 * POLL_S)
        return 0

    qsort = ctypes.CDLL(ctypes.util.find_library("c")).qsort
    items = (ctypes.c_int * 2)(2, 1)
    try:
        lease.phase(COMPILING)
        table.cancel(lease.job_id)
        start = time.monotonic()
        with pytest.raises(CancelRequested):
            qsort(items, 2, ctypes.sizeof(ctypes.c_int), slow_compare)
            assert lease.cancel and not lease.interrupted  # it was raised, and dropped
            while time.monotonic() - start < 5.0:
                time.sleep(0.01)  # a Python phase that does not poll
        assert time.monotonic() - start < 1.0
    finally:
        lease.close()
