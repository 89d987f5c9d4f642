"""The netCDF downloads as the tests read them (``read_netcdf``) and check them against CF-1.11
(``cf_check``, the IOOS compliance checker)."""

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import xarray as xr


def read_netcdf(data: bytes) -> xr.Dataset:
    with tempfile.NamedTemporaryFile(suffix=".nc") as f:
        f.write(data)
        f.flush()
        return xr.open_dataset(f.name, engine="netcdf4", decode_times=False).load()


def cf_check(data: bytes, tmp_path) -> dict:
    """The IOOS compliance checker's CF-1.11 suite on netCDF bytes: its JSON report's counts."""
    path, report = tmp_path / "checked.nc", tmp_path / "report.json"
    path.write_bytes(data)
    checker = str(Path(sys.executable).with_name("compliance-checker"))
    subprocess.run([checker, "--test", "cf:1.11", "-f", "json", "-o", str(report), str(path)], capture_output=True)
    result = json.loads(report.read_text())["cf:1.11"]
    messages = [m for level in ("high_priorities", "medium_priorities", "low_priorities")
                for check in result[level] for m in check["msgs"]]
    return {"high": result["high_count"], "medium": result["medium_count"], "low": result["low_count"],
            "scored": result["scored_points"], "possible": result["possible_points"], "messages": messages}
