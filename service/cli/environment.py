"""The environment variables the CLI reads, read in this one place."""

from __future__ import annotations

import os
from dataclasses import dataclass


@dataclass(frozen=True)
class Environment:
    data: str  # AXISPH_DATA: the default --data folder
    token: str | None  # AXISPH_TOKEN: the default --token (of the client, and of serve)

    @classmethod
    def read(cls) -> Environment:
        return cls(data=os.environ.get("AXISPH_DATA", "axisph-data"), token=os.environ.get("AXISPH_TOKEN"))
