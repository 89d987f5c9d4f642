"""The pagination cursors of ``GET /runs``: a job's ``seq`` (the table's order), opaque to the
client, so that a page boundary holds while jobs are added."""

from __future__ import annotations

import base64


class BadCursor(ValueError):
    """A pagination cursor this table did not hand out."""


def encode_cursor(seq: int) -> str:
    return base64.urlsafe_b64encode(f"seq:{seq}".encode()).decode().rstrip("=")


def decode_cursor(cursor: str) -> int:
    try:
        text = base64.urlsafe_b64decode(cursor + "=" * (-len(cursor) % 4)).decode()
        kind, _, value = text.partition(":")
        if kind != "seq" or not value.isdigit() or int(value) >= 2**63:  # SQLite's integers
            raise ValueError
        return int(value)
    except (ValueError, UnicodeDecodeError):
        raise BadCursor(f"cursor '{cursor}' was not handed out by this server") from None
