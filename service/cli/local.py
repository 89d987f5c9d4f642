"""The commands that work in this process without the service: ``run`` (with a progress bar and
a clean stop on Ctrl-C), ``estimate`` and ``cases``."""

from __future__ import annotations

import json
import signal
from contextlib import contextmanager
from pathlib import Path

import cases
from service import settings as defaults
from service.cli.errors import fail
from service.cli.options import overrides, targets
from service.cli.words import estimate_lines, peaks_table, progress_words


def cmd_run(args) -> int:
    import solver
    from service.checks import scene_errors
    from service.runner import execute
    from service.select import resolve, text

    case = cases.load(args.case, overrides(args.set) | targets(args.accuracy))
    if args.dry_run:
        return print_estimate(case)
    if not args.out:
        return fail(2, "--out is required (the run folder)")
    case, selection = resolve(case)
    if selection is not None:
        print("\n".join(text(selection)))
    if errors := scene_errors(case):
        raise cases.CaseError(errors)
    out = Path(args.out)
    if (refusal := _refusal(args, case, out)) is not None:
        return fail(2, refusal)
    if args.overwrite and not args.resume and out.exists():
        import shutil

        shutil.rmtree(out)
    with _console(args.quiet) as console:
        try:
            summary = execute(case, out, progress=console.progress, should_stop=console.should_stop,
                              phase=console.phase, selection=selection)
        except solver.SolverError as exc:
            return fail(1, f"the run failed: {exc} (results up to the failure are in {out})")
    if summary["status"] == "dismissed":
        return fail(1, f"stopped at t = {summary['t']:.6g} s; results so far are in {out}; "
                       "--resume continues from its last checkpoint")
    return _report(case, out, summary, args.plot)


def _refusal(args, case, out: Path) -> str | None:
    """Why ``--out`` may not take this run (a folder that holds something, without --resume or
    --overwrite; a resumed run of another case), or None."""
    import store

    if out.exists() and any(out.iterdir()) and not (args.resume or args.overwrite):
        return f"--out {out} is not empty; pass --resume to continue it or --overwrite to replace it"
    if args.resume and (out / store.RESULTS).is_dir():
        stored = store.open_run(out).attrs.get("case_hash")
        if stored != cases.case_hash(case):
            return f"--resume: {out} holds a run of another case (hash {stored}); give its own case and --set values"
    return None


class _Console:
    """The callbacks of a run in the terminal: the progress bar's, and the stop a Ctrl-C asks."""

    def __init__(self, bar):
        from service.runner import Eta

        self.bar, self.eta, self.stop = bar, Eta(), []

    def progress(self, fraction, t, info):
        self.bar.n = int(1000 * fraction)
        self.bar.set_postfix_str(progress_words(t, info, self.eta(fraction, float(info.get("wall_time", 0.0)))),
                                 refresh=True)

    def phase(self, text):
        if text is not None:
            self.bar.set_postfix_str(text, refresh=True)

    def should_stop(self) -> bool:
        return bool(self.stop)

    def interrupt(self, signum, frame):
        signal.signal(signal.SIGINT, signal.default_int_handler)
        self.stop.append(signum)


@contextmanager
def _console(quiet: bool):
    """A progress bar (none with ``quiet``), and a first Ctrl-C that stops the run cleanly at its
    next chunk of steps (a second one interrupts)."""
    from tqdm import tqdm

    bar = tqdm(total=1000, bar_format="{percentage:3.0f}%|{bar}| {elapsed} elapsed{postfix}", mininterval=0.5,
               disable=quiet)
    console = _Console(bar)
    previous = signal.signal(signal.SIGINT, console.interrupt)
    try:
        yield console
    finally:
        signal.signal(signal.SIGINT, previous)
        bar.close()


def _report(case, out: Path, summary: dict, plot: bool) -> int:
    """The end of a run in words: status, time, steps, the gauges' peaks, and with ``plot`` the
    gauges' figure."""
    import store

    run = store.open_run(out)
    print(f"{case.name}: {summary.get('status')} at t = {summary.get('t', float('nan')):.6g} s, "
          f"{summary.get('steps', '?')} steps, {summary.get('wall_time', 0.0):.1f} s wall; results in {out}")
    print(peaks_table(run.gauges))
    if plot:
        from service import plots

        (out / "gauges.png").write_bytes(plots.png(plots.figure("gauges", run.gauges, case.name, case)))
        print(f"plot: {out / 'gauges.png'}")
    return 0


def cmd_estimate(args) -> int:
    return print_estimate(cases.load(args.case, overrides(args.set) | targets(args.accuracy)))


def print_estimate(case) -> int:
    """What ``service.checks.assess`` knows of a case before it runs, in words (or its errors,
    exit 2)."""
    from service.checks import assess

    assessed = assess(case.model_dump(mode="json"), defaults.MAX_PARTICLES)
    if assessed["errors"]:
        raise cases.CaseError(assessed["errors"])
    print("\n".join(estimate_lines(case.name, case.model, assessed["estimate"]) + assessed["warnings"]))
    return 0


def cmd_cases(args) -> int:
    if args.name:
        print(json.dumps(cases.load(args.name).model_dump(mode="json"), indent=2))
        return 0
    for name in cases.library():
        case = cases.load(name)
        print(f"{name:<28} {case.model:<10} {case.description}")
    return 0
