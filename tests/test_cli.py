"""The ``axisph`` command line: ``run`` in-process, and the job commands locally and via --url."""

import json
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

import store
from service import cli
from service.cli import words
from service.settings import Settings
from service.worker import work
from tests.servers import SPH, SPH_ROWS, TOKEN, wait_for

AXISPH = str(Path(sys.executable).with_name("axisph"))
EMPIRICAL = ["--set", "model=empirical"]


def test_cases_console_script():
    out = subprocess.run([AXISPH, "cases"], capture_output=True, text=True, check=True).stdout
    assert "shock-tnt-8.3kg" in out


def test_run_summary_and_plot(tmp_path, capsys):
    out = tmp_path / "demo"
    assert cli.main(["run", "shock-tnt-8.3kg", "--out", str(out), *EMPIRICAL, "--plot", "--quiet"]) == 0
    printed = capsys.readouterr().out
    gauges = store.open_run(out).gauges.load()
    p = gauges["pressure"].sel(gauge="R1m").values
    i = int(np.argmax(p))
    row = next(line for line in printed.splitlines() if line.split()[:1] == ["R1m"])
    assert row.split()[3:] == [f"{p[i] * 1e-6:.4g}", f"{gauges['time'].values[i] * 1e3:.4g}"]
    assert (out / "gauges.png").read_bytes().startswith(b"\x89PNG")

    # A second run into the same folder is refused (nothing is overwritten unasked) ...
    assert cli.main(["run", "shock-tnt-8.3kg", "--out", str(out), *EMPIRICAL, "--quiet"]) == 2
    assert "--overwrite" in capsys.readouterr().err
    # ... unless asked to.
    assert cli.main(["run", "shock-tnt-8.3kg", "--out", str(out), *EMPIRICAL, "--set", "time.t_end=7e-4",
                     "--overwrite", "--quiet"]) == 0
    assert store.open_run(out).gauges.sizes["time"] == 701
    # Resuming it with another case is refused, naming the mismatch.
    assert cli.main(["run", "shock-tnt-8.3kg", "--out", str(out), *EMPIRICAL, "--resume", "--quiet"]) == 2
    assert "another case" in capsys.readouterr().err


def test_estimate_and_dry_run(tmp_path, capsys, sph_compiled):
    assert cli.main(["estimate", "shock-tnt-8.3kg", "--set", "model=1d", "--set", "resolution.particles_per_radius=100"]) == 0
    printed = capsys.readouterr().out
    assert "shock-tnt-8.3kg (1d)" in printed and "spherical_reference.txt" in printed
    assert "peak_pressure    -4.3 % to -3.8 %  (measured)" in printed
    out = tmp_path / "never"
    sets = ["--set=resolution.particles_per_radius=4", "--set=domain.size=auto", "--set=time.t_end=1e-4"]
    assert cli.main(["run", "shock-tnt-8.3kg", "--out", str(out), *sets, "--dry-run"]) == 0
    printed = capsys.readouterr().out
    assert " steps, expected wall time " in printed and "particle-steps/s" in printed and not out.exists()
    assert cli.main(["estimate", "shock-tnt-8.3kg", "--set", "charges.0.mass=-1"]) == 2
    assert "charges.0.mass" in capsys.readouterr().err


def test_an_accuracy_target_picks_the_model_and_the_results_say_so(tmp_path, capsys):
    """``--accuracy peak=5%``: the fits' committed band (-3.8 to +4.4 %) meets it and costs least;
    the run records the pick in its results' attributes. Too tight a target is refused, exit 2."""
    out = tmp_path / "picked"
    assert cli.main(["run", "shock-tnt-8.3kg", "--accuracy", "peak=5%", "--out", str(out), "--quiet"]) == 0
    assert "picked empirical" in capsys.readouterr().out
    run = store.open_run(out)
    assert run.attrs["selection"]["model"] == "empirical" and run.case["model"] == "empirical"
    assert run.attrs["selection"]["target"] == {"peak_pressure": 0.05}
    # the same as a fraction, with --dry-run and estimate: nothing runs, the pick is printed
    assert cli.main(["run", "shock-tnt-8.3kg", "--accuracy", "peak_pressure=0.02", "--dry-run"]) == 0
    assert "picked 1d at " in capsys.readouterr().out
    assert cli.main(["estimate", "shock-tnt-8.3kg", "--accuracy", "peak=0.2%"]) == 2
    assert "accuracy.peak_pressure: no model here meets +-0.2 %" in capsys.readouterr().err
    assert cli.main(["estimate", "shock-tnt-8.3kg", "--accuracy", "max=5%"]) == 2  # max_radius or max_radius_time
    assert "--accuracy" in capsys.readouterr().err


def test_bad_case_exits_2_naming_the_field(tmp_path, capsys):
    assert cli.main(["run", "shock-tnt-8.3kg", "--out", str(tmp_path / "x"), "--set", "charges.0.mass=-1"]) == 2
    assert "charges.0.mass" in capsys.readouterr().err
    assert cli.main(["run", "shock-tnt-8.3kg", "--out", str(tmp_path / "x"), "--set", "nokey"]) == 2
    assert "--set" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_blow_up_exits_1_keeping_what_was_written(tmp_path, capsys, sph_compiled):
    out = tmp_path / "blown"
    sets = [f"--set={k}={json.dumps(v)}" for k, v in (SPH["set"] | {"time.max_steps": 3}).items()]
    assert cli.main(["run", SPH["case"], "--out", str(out), *sets, "--quiet"]) == 1
    assert "time.max_steps = 3" in capsys.readouterr().err
    run = store.open_run(out)
    assert run.attrs["status"] == "failed" and run.diagnostics.sizes["time"] > 0


def csv_header(path) -> int:
    """Lines to skip to a downloaded CSV's rows: its comment lines (the provenance) and its header."""
    lines = path.read_text().splitlines()
    return next(i for i, line in enumerate(lines) if not line.startswith("#")) + 1


def test_job_commands_locally(tmp_path, capsys):
    data = ["--data", str(tmp_path / "data")]
    assert cli.main(["submit", "shock-tnt-8.3kg", *EMPIRICAL, *data]) == 0
    run_id = capsys.readouterr().out.strip()
    assert cli.main(["status", run_id, *data]) == 0
    assert "accepted" in capsys.readouterr().out
    work(Settings(data=tmp_path / "data"), once=True)  # what `axisph worker` does, until the queue is empty
    assert cli.main(["status", *data]) == 0
    assert "successful" in capsys.readouterr().out
    csv = tmp_path / "g.csv"
    assert cli.main(["fetch", run_id, "gauges", "--format", "csv", "-o", str(csv), *data]) == 0
    table = np.loadtxt(csv, delimiter=",", comments="#", skiprows=csv_header(csv))
    stored = store.open_run(tmp_path / "data" / "runs" / run_id).gauges
    assert np.array_equal(table[:, 1], stored["pressure"].values[:, 0])
    assert cli.main(["status", "f" * 32, *data]) == 2
    assert "404" in capsys.readouterr().err


def test_job_commands_against_a_server(tmp_path, capsys, token_server):
    server = token_server
    url = ["--url", server.url, "--token", TOKEN]
    assert cli.main(["submit", "shock-tnt-8.3kg", *EMPIRICAL, "--wait", "--quiet", *url]) == 0
    out = capsys.readouterr().out.split()
    run_id = out[0]
    assert "successful" in out
    assert cli.main(["fetch", run_id, "gauges", "--format", "csv", "-o", str(tmp_path / "g.csv"), *url]) == 0
    table = np.loadtxt(tmp_path / "g.csv", delimiter=",", comments="#", skiprows=csv_header(tmp_path / "g.csv"))
    stored = store.open_run(server.data / "runs" / run_id).gauges
    assert np.array_equal(table[:, 0], stored["time"].values)
    png = tmp_path / "g.png"
    assert cli.main(["plot", run_id, "-o", str(png), *url]) == 0
    assert png.read_bytes().startswith(b"\x89PNG")
    assert cli.main(["status", run_id, "--url", server.url, "--token", ""]) == 3  # no token: refused
    assert "401" in capsys.readouterr().err
    assert cli.main(["submit", "shock-tnt-8.3kg", "--set", "time.cfl=99", *url]) == 2
    assert "time.cfl" in capsys.readouterr().err
    assert cli.main(["status", "--url", "http://127.0.0.1:9"]) == 3  # no server there


def test_ctrl_c_stops_cleanly_and_resume_finishes(tmp_path, capsys, sph_compiled):
    out = tmp_path / "run"
    sets = [f"--set={k}={json.dumps(v)}" for k, v in (SPH["set"] | {"output.checkpoint_every": 0.2}).items()]

    def ctrl_c():  # as a terminal would, once the run has a checkpoint
        wait_for(lambda: (out / store.CHECKPOINT).is_file(), what="no checkpoint")
        os.kill(os.getpid(), signal.SIGINT)

    previous = signal.signal(signal.SIGINT, lambda *_: None)  # a late Ctrl-C must not end pytest
    try:
        threading.Thread(target=ctrl_c, daemon=True).start()
        assert cli.main(["run", SPH["case"], "--out", str(out), *sets, "--quiet"]) == 1
    finally:
        signal.signal(signal.SIGINT, previous)
    assert "--resume" in capsys.readouterr().err
    stopped = store.open_run(out)
    assert stopped.attrs["status"] == "dismissed" and stopped.gauges.sizes["time"] < SPH_ROWS
    assert cli.main(["run", SPH["case"], "--out", str(out), *sets, "--resume", "--quiet"]) == 0
    run = store.open_run(out)
    assert run.attrs["status"] == "successful" and run.attrs["resumes"] == 1
    t = run.gauges["time"].values
    assert t.size == SPH_ROWS and np.all(np.diff(t) > 0)


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("axisph: "), err
    return err


def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys):
    out = ["--out", str(tmp_path / "x"), "--quiet"]
    for sets, words in ((["resolution.dx=5"], "resolution: dx = 5 m puts no particle"),  # the solver refuses it
                        (["charges.0.mass=true"], "charges.0.mass"),
                        (["charges.0.mass=nan"], "finite"),
                        (["charges.0.mass=1e5", "resolution.particles_per_radius=5"], "lies inside charges.0"),
                        (["output.snapshot_times=[0.5]", "model=empirical"], "never taken")):
        args = [a for s in sets for a in ("--set", s)]
        assert cli.main(["run", "shock-tnt-8.3kg", *args, *out]) == 2, sets
        assert words in _one_line_error(capsys)
    assert not (tmp_path / "x" / store.RESULTS).exists()


def test_submit_wait_fails_fast_without_a_server_or_worker(tmp_path, capsys):
    start = time.monotonic()
    assert cli.main(["submit", "shock-tnt-8.3kg", *EMPIRICAL, "--wait", "--url", "http://127.0.0.1:9"]) == 3
    assert "no server answers at http://127.0.0.1:9" in _one_line_error(capsys)
    data = tmp_path / "data"
    assert cli.main(["submit", "shock-tnt-8.3kg", *EMPIRICAL, "--wait", "--data", str(data)]) == 3
    assert "no worker" in _one_line_error(capsys)
    assert not (data / "jobs.sqlite").exists()  # refused before anything was queued
    assert time.monotonic() - start < 10


def test_progress_says_what_it_waits_for(tmp_path, capsys, monkeypatch):
    """The bar names the phases without progress (a kernel compiled in the run's path: here a
    fresh Numba function, as on a machine that has compiled nothing yet), then shows the elapsed
    time and the ETA, and a particle count only where there are particles."""
    from numba import njit

    import solver

    @njit
    def fresh(x):
        return x + 1

    real_run = solver.run

    def run_after_a_compilation(model, sink, **kw):
        fresh(1)
        return real_run(model, sink, **kw)

    monkeypatch.setattr(solver, "run", run_after_a_compilation)
    assert cli.main(["run", "shock-tnt-8.3kg", "--out", str(tmp_path / "r"), *EMPIRICAL]) == 0
    bar = capsys.readouterr().err
    assert "building the model" in bar and "compiling kernels (first run only, up to ~1.5 min)" in bar
    assert "elapsed, ETA" in bar and "t = 0.001 s, step 1001" in bar
    assert "particles" not in bar and "elapsed," in bar and "| ," not in bar
    assert words.progress_words(1e-4, {"step": 3, "n_particles": 4418}, eta=65) == "ETA 1:05, t = 0.0001 s, step 3, 4418 particles"


def test_serve_prints_its_url(token_server):
    assert f"axisph: listening on {token_server.url} " in token_server.logs()


def test_the_readme_demo_runs_twice(tmp_path):
    """The README's first command, as given (its `axisph run` part, made a fast tier here), twice."""
    readme = (Path(__file__).parents[1] / "README.md").read_text()
    command = next(line for line in readme.splitlines() if "axisph run" in line and "&&" in line)
    args = shlex.split(command.split("&&")[-1])[1:] + EMPIRICAL
    for _ in range(2):
        done = subprocess.run([AXISPH, *args, "--quiet"], cwd=tmp_path, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
    assert (tmp_path / "runs" / "demo" / "gauges.png").is_file()
