"""How a worker ends a job: the solver's verdict fails it at once, an infrastructure failure
queues it again, and a cancel in a phase that does not poll acts within a second: while the model
is built even when its first raise is dropped inside a callback from C or cleared silently, or
when the main thread is in C code that no signal handler interrupts; while kernels compile
without a signal, raised at the next compilation's start."""

import ctypes
import ctypes.util
import hashlib
import threading
import time

import numpy as np
import pytest

import cases
import store
from service.jobs import JobTable
from service.runner import BUILDING, COMPILING, CancelRequested, ResultsWriter
from service.settings import Settings
from service.worker import POLL_S, Lease, run_claimed, work
from tests.servers import QUICK, SPH
from tests.store.store_synthetic import layout_of, rows, shock_case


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


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # the drop this test makes
def test_a_cancel_dropped_in_a_callback_from_c_is_raised_again(tmp_path):
    """libc's qsort calls back into Python while the model is built: the cancel's signal arrives
    during the callback, whose raise the interpreter drops. The cancel must still end the phase,
    within a second."""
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
        lease.phase(BUILDING)
        table.cancel(lease.job_id)
        start = time.monotonic()
        with pytest.raises(CancelRequested):
            qsort(items, 2, ctypes.sizeof(ctypes.c_int), slow_compare)
            assert lease.cancel and lease.interrupted  # it was raised, and dropped
            while time.monotonic() - start < 5.0:
                time.sleep(0.01)  # a Python phase that does not poll
        assert time.monotonic() - start < 1.0
    finally:
        lease.close()


def _c_code_for(seconds: float):
    """A call that holds the main thread in C for about ``seconds`` (PBKDF2 in OpenSSL: no Python
    runs inside it, so a signal handler waits for its return, as it does while LLVM optimises a
    kernel); the iteration count is timed on this machine first."""
    n = 20_000
    start = time.perf_counter()
    hashlib.pbkdf2_hmac("sha256", b"key", b"salt", n)
    n = max(n, int(n * seconds / (time.perf_counter() - start)))
    return lambda: hashlib.pbkdf2_hmac("sha256", b"key", b"salt", n)


def _cancel_in(table, lease, run_dir, seen, phase) -> tuple[float, threading.Thread]:
    """Enter ``phase`` and cancel the job; returns when, and a thread that records in ``seen``
    when (s after that) the job is first recorded as dismissed, and the status of its results
    then (it gives up after 5 s)."""
    lease.phase(phase)
    start = time.monotonic()
    table.cancel(lease.job_id)

    def watch():
        while "dismissed" not in seen and time.monotonic() - start < 5.0:
            if table.get(lease.job_id).status == "dismissed":
                seen["dismissed"] = time.monotonic() - start
                seen["results"] = (run_dir / store.RESULTS).exists() and store.open_run(run_dir).attrs["status"]
            time.sleep(0.01)

    watcher = threading.Thread(target=watch)
    watcher.start()
    return start, watcher


def _started_lease(tmp_path):
    """A claimed shock job's lease, its writer attached and one gauge row written."""
    table = JobTable(tmp_path / "jobs.sqlite")
    case = shock_case()
    table.submit(case.model_dump(mode="json"), cases.case_hash(case))
    lease = Lease(table, table.claim("w", 10), "w", 10, threading.Event())
    writer = ResultsWriter(tmp_path / "run", [])
    lease.attach(writer)
    writer.start(layout_of(case))
    t = np.array([0.0])
    writer.gauges(t, rows("gauges", case, t)["pressure"])
    return table, case, lease, writer


def test_a_cancel_whose_raise_is_cleared_silently_is_raised_again_and_ends_the_run(tmp_path):
    """Code that clears the cancel's raise without a report (as C code calling PyErr_Clear does)
    keeps the main thread in its phase: within a second the lease thread has recorded the job
    and its results as dismissed, and it raises again until a raise gets through."""
    table, case, lease, writer = _started_lease(tmp_path)
    seen, cleared = {}, 0
    try:
        start, watcher = _cancel_in(table, lease, tmp_path / "run", seen, BUILDING)
        while time.monotonic() - start < 3.0:
            try:
                time.sleep(0.01)  # a Python phase that does not poll
            except CancelRequested:
                cleared += 1
        watcher.join()
    finally:
        lease.close()
    assert cleared >= 2, cleared  # raised again after the first was cleared
    assert seen.get("dismissed", 99.0) < 1.0 and seen["results"] == "dismissed", seen
    assert lease.ended and table.get(lease.job_id).status == "dismissed"


def test_a_cancel_that_cannot_interrupt_c_code_ends_the_run_from_the_lease(tmp_path):
    """The main thread is in C for 3 s after the cancel: within a second the lease thread has
    closed the results as dismissed and recorded the job so; the main thread raises
    CancelRequested as soon as it is back, and what its unwinding hands the writer is dropped."""
    table, case, lease, writer = _started_lease(tmp_path)
    c_code = _c_code_for(3.0)
    seen = {}
    try:
        start, watcher = _cancel_in(table, lease, tmp_path / "run", seen, BUILDING)
        with pytest.raises(CancelRequested):
            try:
                c_code()
            finally:
                back = time.monotonic() - start
            while time.monotonic() - start < back + 5.0:
                time.sleep(0.01)  # a Python phase that does not poll
        assert time.monotonic() - start < back + 1.0
        # what the solver's unwinding hands over (its last rows, its end as failed): dropped
        writer.gauges(np.array([1e-6]), rows("gauges", case, np.array([1e-6]))["pressure"])
        writer.finish("failed", "CancelRequested")
        watcher.join()
    finally:
        lease.close()
    # ended within a second, while the C code still held the main thread
    assert seen.get("dismissed", 99.0) < min(1.0, back) and seen["results"] == "dismissed", (seen, back)
    run = store.open_run(tmp_path / "run")
    assert run.attrs["status"] == "dismissed" and run.gauges.sizes["time"] == 1


def test_a_cancel_is_recorded_even_when_the_results_cannot_be_closed(tmp_path):
    """The lease thread's dismissal of the results raises: it is logged, the job is recorded as
    dismissed all the same, and the lease thread goes on (it signals the main thread until a
    raise gets through)."""
    table = JobTable(tmp_path / "jobs.sqlite")
    case = cases.load(QUICK["case"], QUICK["set"])
    table.submit(case.model_dump(mode="json"), cases.case_hash(case))
    lease = Lease(table, table.claim("w", 10), "w", 10, threading.Event())

    class Unclosable:
        run_dir = tmp_path / "run"

        def dismiss(self):
            raise RuntimeError("the results cannot be written")

    lease.attach(Unclosable())
    seen = {}
    try:
        start, watcher = _cancel_in(table, lease, tmp_path / "run", seen, BUILDING)
        with pytest.raises(CancelRequested):
            while time.monotonic() - start < 3.0:
                try:
                    time.sleep(0.01)
                except CancelRequested:
                    if not lease.ended:
                        continue  # cleared, until the lease thread has ended the run
                    raise
        watcher.join()
    finally:
        lease.close()
    assert seen.get("dismissed", 99.0) < 1.0, seen


def test_a_cancel_while_compiling_sends_no_signal_ends_the_run_and_raises_at_the_next_compilation(tmp_path):
    """While Numba compiles no signal is sent (a raise inside the compiler can land in one of
    llvmlite's callbacks from C++, which then hands LLVM a null result: a worker crashed so): the
    lease thread records the job and its results as dismissed within a second, and the cancel is
    raised when the next compilation starts (runner.compile_phases reports each start)."""
    table, case, lease, writer = _started_lease(tmp_path)
    seen = {}
    try:
        start, watcher = _cancel_in(table, lease, tmp_path / "run", seen, COMPILING)
        while time.monotonic() - start < 1.5:
            time.sleep(0.01)  # compiling: nothing may be raised here
        watcher.join()
        with pytest.raises(CancelRequested):
            lease.phase(COMPILING)  # the next compilation's start
    finally:
        lease.close()
    assert seen.get("dismissed", 99.0) < 1.0 and seen["results"] == "dismissed", seen
    assert store.open_run(tmp_path / "run").attrs["status"] == "dismissed"
