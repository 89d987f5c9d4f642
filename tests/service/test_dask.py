"""The Dask executor on a LocalCluster: a 3-point sweep, and progress and cancellation of a
running SPH job; results land in the shared data folder."""

import numpy as np
import pytest
from distributed import Client, LocalCluster

import cases
import store
from service import cli
from service.executors import DaskExecutor
from service.jobs import JobTable
from service.settings import Settings
from tests.servers import SPH, SPH_ROWS, wait_for


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        yield cluster


def test_sweep_on_a_local_cluster(tmp_path, capsys, cluster):
    rc = cli.main(["sweep", "shock-tnt-8.3kg", "--set", "model=empirical", "--vary", "charges.0.mass=1,2,4",
                   "--dask", cluster.scheduler_address, "--data", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0, out
    jobs, _ = JobTable(tmp_path / "jobs.sqlite").list()
    assert len(jobs) == 3 and all(j.status == "successful" and j.lease_owner is None for j in jobs)
    assert all(j.attempts == 1 for j in jobs)
    assert all(line.split()[2] == "successful" for line in out.splitlines()[1:])
    peaks = store.stack([tmp_path / "runs" / j.id for j in jobs], "gauges", "pressure", names="R1m")
    by_mass = peaks.max("time").sortby("charges.0.mass")
    assert by_mass["charges.0.mass"].values.tolist() == [1.0, 2.0, 4.0]
    assert np.all(np.diff(by_mass.values.ravel()) > 0)  # a bigger charge, a stronger shock


def test_progress_and_cancel_on_dask(tmp_path, cluster, sph_compiled):
    settings = Settings(data=tmp_path, lease_s=5.0)
    table = JobTable(settings.db)
    case = cases.load(SPH["case"], SPH["set"])
    job, _ = table.submit(case.model_dump(mode="json"), cases.case_hash(case))
    with Client(cluster) as client:
        executor = DaskExecutor(settings, client=client)
        executor.start()
        try:
            seen = wait_for(lambda: (j := table.get(job.id)).fraction >= 0.05 and j, what="no progress from dask")
            assert seen.status == "running" and seen.lease_owner == executor.owner and seen.sim_time > 0
            table.cancel(job.id)
            done = wait_for(lambda: (j := table.get(job.id)).status != "running" and j, what="not stopped")
        finally:
            executor.stop()
    assert done.status == "dismissed" and done.fraction < 1.0, done
    partial = store.open_run(settings.run_dir(job.id))
    assert partial.attrs["status"] == "dismissed" and 0 < partial.gauges.sizes["time"] < SPH_ROWS
