"""The values of the options that shape a case: ``--set``, ``--accuracy``, and the case argument
(a library name or a TOML file)."""

from __future__ import annotations

import argparse

import cases


def overrides(pairs: list[str]) -> dict[str, str]:
    """``--set key.path=value`` (repeated) as overrides ``{"key.path": "value"}``."""
    out = {}
    for pair in pairs or []:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise cases.CaseError([("--set", f"'{pair}' is not key.path=value")])
        out[key.strip()] = value.strip()
    return out


def targets(specs: list[str] | None) -> dict[str, float]:
    """``--accuracy peak=5%,arrival_time=0.01`` as overrides ``{"accuracy.peak_pressure": 0.05,
    ...}``: each quantity by its name in ``cases.schema.Accuracy`` (the error model's) or a start
    of it that names one alone, each target a fraction or a per cent."""
    from cases.schema import Accuracy

    names, out = list(Accuracy.model_fields), {}
    for item in (part.strip() for spec in specs or [] for part in spec.split(",")):
        key, sep, value = (x.strip() for x in item.partition("="))
        found = [n for n in names if n == key] or [n for n in names if key and n.startswith(key)]
        if not sep or len(found) != 1:
            raise cases.CaseError([("--accuracy", f"'{item}' is not quantity=fraction (or per cent, 5%) with one "
                                                  f"quantity of {', '.join(names)}")])
        try:
            out[f"accuracy.{found[0]}"] = float(value.removesuffix("%")) / (100.0 if value.endswith("%") else 1.0)
        except ValueError:
            raise cases.CaseError([("--accuracy", f"'{value}' is no fraction (0.05) or per cent (5%)")]) from None
    return out


def positive(text: str) -> float:
    """An argparse type: a number above 0."""
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text} is not a positive number")
    return value


def case_body(case: str):
    """A library name is sent as is; a TOML file is sent inline."""
    return case if case in cases.library() else cases.read(case)
