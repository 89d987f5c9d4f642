"""Loading, overriding and hashing cases.

``load("shock-tnt-8.3kg")`` reads the library entry; ``load("my.toml")`` a file; ``load_dict``
validates a mapping (the JSON body of ``POST /runs``). Overrides are ``{"charges.0.mass": 1.0}``:
dotted paths into the case, list items by index, values parsed as TOML scalars when given as
strings (so ``--set time.t_end=2e-4`` on the command line is a float).
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import re
import tomllib
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from cases.schema import Case

LIBRARY = Path(__file__).parent / "library"
# Alternatives of which a case gives one: overriding one drops the others, so that
# ``--set resolution.dx=0.01`` works on a case that gives particles_per_radius, and an accuracy
# target (``accuracy.<quantity>``) on a case that gives a model and spacing (and back), and
# ``--set domain.shape=box`` on a far-field sphere case.
PICKED = ("model", "resolution.dx", "resolution.particles_per_radius", "initial.remap")
ALTERNATIVES = {
    "resolution.dx": ("resolution.particles_per_radius", "accuracy"),
    "resolution.particles_per_radius": ("resolution.dx", "accuracy"),
    "model": ("accuracy",),
    "initial.remap": ("accuracy",),
    "accuracy": PICKED,
    "domain.shape=box": ("domain.radius",),  # keyed "path=value": dropped when the box is chosen
}


_NAMED = re.compile(r"^([a-z_][a-z0-9_]*(?:\.[a-z0-9_]+)*): (.+)$", re.S)


class CaseError(ValueError):
    """A case that does not validate. ``errors`` lists ``(field, message)`` pairs."""

    def __init__(self, errors: list[tuple[str, str]]):
        self.errors = errors
        super().__init__("; ".join(f"{f}: {m}" if f else m for f, m in errors))


def library() -> dict[str, Path]:
    """Names of the library cases and their files."""
    return {p.stem: p for p in sorted(LIBRARY.glob("*.toml"))}


def _parse_scalar(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except ValueError:  # not TOML (TOMLDecodeError), or an integer of more digits than Python converts
        return text


def apply_overrides(data: dict, overrides: dict[str, Any] | None) -> dict:
    """Return a copy of ``data`` with each dotted ``key.path`` set to its value (dropping its
    ``ALTERNATIVES``). Overrides that set both an accuracy target and a model, spacing or remap
    are refused: either could be meant."""
    out = copy.deepcopy(data)
    targets = [p for p in overrides or {} if p.split(".")[0] == "accuracy"]
    picked = [p for p in overrides or {} if p in PICKED or p.startswith("initial.remap.")]
    if targets and picked:
        raise CaseError([(targets[0], f"an accuracy target picks the model and resolution; these overrides also set "
                                      f"{', '.join(picked)} (give one or the other)")])
    for path, value in (overrides or {}).items():
        if isinstance(value, str):
            value = _parse_scalar(value)
        name = "accuracy" if path in targets else path
        for other in ALTERNATIVES.get(name, ()) + ALTERNATIVES.get(f"{name}={value}", ()):
            if other in (overrides or {}):
                continue  # set in the same request: that value stands
            *sections, key = other.split(".")
            node = out
            for section in sections:
                node = node.get(section) if isinstance(node, dict) else None
            if isinstance(node, dict) and node.pop(key, None) is not None and other == "accuracy" \
                    and out.get("model") == "auto":
                del out["model"]  # the model the dropped target was to pick
        keys = path.split(".")
        node: Any = out
        for depth, key in enumerate(keys):
            last = depth == len(keys) - 1
            where = ".".join(keys[: depth + 1])
            if isinstance(node, list):
                if not key.isdigit() or int(key) >= len(node):
                    raise CaseError([(where, f"no list item {key} (the list has {len(node)} items)")])
                if last:
                    node[int(key)] = value
                else:
                    node = node[int(key)]
            elif isinstance(node, dict):
                if last:
                    node[key] = value
                else:
                    node = node.setdefault(key, {})
            else:
                raise CaseError([(where, "cannot set a field below a scalar value")])
    return out


def _field(loc: tuple) -> str:
    return ".".join(str(p) for p in loc)


def _unfit_values(value: Any, where: str = "") -> list[tuple[str, str]]:
    """Values no case field takes, whatever its type: NaN and infinities (TOML and Python's JSON
    parser accept them; every field's range check would let an infinity through, or word a NaN as
    out of range), and strings that are not Unicode text (JSON escapes can make lone surrogates)."""
    if isinstance(value, dict):
        return [e for k, v in value.items() for e in _unfit_values(v, f"{where}.{k}" if where else str(k))]
    if isinstance(value, list):
        return [e for i, v in enumerate(value) for e in _unfit_values(v, f"{where}.{i}" if where else str(i))]
    if isinstance(value, float) and not math.isfinite(value):
        return [(where, f"must be a finite number, not {value}")]
    if isinstance(value, str):
        try:
            value.encode()
        except UnicodeEncodeError:
            return [(where, "must be Unicode text (it holds a lone surrogate)")]
    return []


def load_dict(data: dict, overrides: dict[str, Any] | None = None) -> Case:
    """Validate a mapping (after overrides) into a ``Case``; raise ``CaseError`` naming fields.
    Validation is strict about types (``true`` is no number, ``"1e-3"`` in a case's own data no
    float; an override given as a string is parsed as a TOML value first)."""
    data = apply_overrides(data, overrides)
    unfit = _unfit_values(data)
    if unfit:
        raise CaseError(unfit)
    try:
        return Case.model_validate(data, strict=True)
    except ValidationError as exc:
        errors = []
        for e in exc.errors():
            msg = e["msg"].removeprefix("Value error, ")
            if e["type"] == "extra_forbidden":
                msg = "unknown key"
            errors += _scene_errors(msg) if not e["loc"] else [(_field(e["loc"]), msg)]
        raise CaseError(errors) from None


def _scene_errors(msg: str) -> list[tuple[str, str]]:
    """The case-level validators' messages, "field: why" one per line, as (field, why) pairs; a
    message that does not name its field stays whole, with no field."""
    parts = [_NAMED.match(p) for p in msg.split("\n")]
    if all(parts):
        return [(m.group(1), m.group(2)) for m in parts]
    return [("", msg)]


def read(name_or_path: str | Path) -> dict:
    """Raw mapping of a library case (by name) or a TOML file."""
    lib = library()
    path = lib.get(str(name_or_path), Path(name_or_path))
    if not path.is_file():
        raise CaseError([("case", f"'{name_or_path}' is neither a library case ({', '.join(lib)}) nor a TOML file")])
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise CaseError([("case", f"{path}: {exc}")]) from None


def load(name_or_path: str | Path, overrides: dict[str, Any] | None = None) -> Case:
    """Load a library case or TOML file, apply overrides, validate."""
    return load_dict(read(name_or_path), overrides)


def case_hash(case: Case) -> str:
    """Content hash of a validated case: SHA-256 of its canonical JSON (defaults filled in)."""
    text = json.dumps(case.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()
