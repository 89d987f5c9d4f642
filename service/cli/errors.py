"""How a command fails: an exit status and one line on stderr (the ``service.cli`` docstring
says which status means what)."""

from __future__ import annotations

import sys


class RequestFailed(Exception):
    def __init__(self, code: int, message: str):
        self.code = code
        super().__init__(message)


def fail(code: int, message: str) -> int:
    print(f"axisph: {message}", file=sys.stderr)
    return code
