"""How a worker ends a job: the solver's verdict fails it at once, an infrastructure failure
queues it again."""

import threading

import cases
import store
from service.jobs import JobTable
from service.settings import Settings
from service.worker import run_claimed, work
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
