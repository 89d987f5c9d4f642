"""The ``axisph`` command line.

``axisph run`` runs a case in this process (progress bar, summary, ``--plot``). The job
commands (``submit``, ``status``, ``cancel``, ``fetch``, ``plot``, ``sweep``) talk to a server
with ``--url``; without it they talk to the same API in-process, over the job table and runs in
``--data`` (a worker or server on that folder executes the queued jobs; ``sweep`` starts its own
executor). ``serve`` and ``worker`` start the service.

Exit status: 0 done, 1 the run failed (solver blow-up, failed job), 2 bad input (case errors
name the field), 3 the server refused or could not be reached. Every error is one line on
stderr.

The commands: ``local`` (run, estimate, cases), ``runs`` (the job commands, over ``api``),
``serve`` (serve, worker); their options in ``parser``, the environment in ``environment``.
"""

from __future__ import annotations

import httpx

import cases
from service.cli.environment import Environment
from service.cli.errors import RequestFailed, fail
from service.cli.options import overrides as _overrides  # noqa: F401 (benchmarks/bubble_*.py import it by this name)
from service.cli.parser import parser


def main(argv: list[str] | None = None) -> int:
    """The ``axisph`` command: its options, the environment read once, and each failure as its
    exit status (module docstring)."""
    env = Environment.read()
    args = parser(env).parse_args(argv)
    if hasattr(args, "token"):  # --token, else $AXISPH_TOKEN (an empty one is none)
        args.token = args.token or env.token or None
    try:
        return args.func(args)
    except cases.CaseError as exc:
        return fail(2, f"bad case: {exc}")
    except RequestFailed as exc:
        return fail(exc.code, str(exc))
    except (OSError, httpx.TransportError) as exc:
        return fail(3, f"{type(exc).__name__}: {exc}")
    except KeyboardInterrupt:
        return fail(130, "interrupted")

