"""JSON for results: numpy values made plain, and no NaN ever written (a missing quantity is null)."""

from __future__ import annotations

import json
import math
from pathlib import Path

from .errors import OutputError, ParameterError


def json_default(o):
    """``json.dumps(default=...)``: numpy arrays and scalars, complex numbers as [re, im]."""
    import numpy as np

    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    if isinstance(o, complex):
        return [o.real, o.imag]
    raise TypeError(type(o).__name__)


def finite_or_none(obj):
    """The same structure with every non-finite float replaced by None (strict JSON)."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_or_none(v) for v in obj]
    return obj


def plain(obj):
    """``obj`` as plain JSON types (numpy converted, NaN -> None)."""
    return finite_or_none(json.loads(json.dumps(obj, default=json_default)))


def write_json(path, obj) -> Path:
    """Write ``obj`` as indented JSON; an unwritable path is an OutputError naming it."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(obj, indent=2, default=json_default))
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def _encode_float(obj):
    """Inputs keep every value: a non-finite float becomes the string "inf", "-inf" or "nan"."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    if isinstance(obj, dict):
        return {k: _encode_float(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_encode_float(v) for v in obj]
    return obj


def dataclass_to_dict(obj) -> dict:
    """A (possibly nested) dataclass as plain JSON types, losslessly (non-finite floats as the
    strings "inf", "-inf", "nan"): what :func:`dataclass_from_dict` reads back."""
    import dataclasses

    return json.loads(json.dumps(_encode_float(dataclasses.asdict(obj)), default=json_default))


def dataclass_from_dict(cls, data, what: str | None = None):
    """``cls(**data)`` for a (possibly nested) frozen dataclass, nested dataclasses built from their
    own dicts; a missing key takes the field's default, an unknown key is a ParameterError naming
    the valid ones; "inf", "-inf" and "nan" in a float field are those floats."""
    import dataclasses
    import typing

    what = what or cls.__name__
    if not isinstance(data, dict):
        raise ParameterError(f"{what}: expected an object of fields, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ParameterError(f"{what}: unknown field(s) {', '.join(unknown)}; fields: {', '.join(fields)}")
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for name, value in data.items():
        kind = hints.get(name)
        if dataclasses.is_dataclass(kind):
            value = dataclass_from_dict(kind, value, f"{what}.{name}")
        elif isinstance(value, str) and value in ("inf", "-inf", "nan") and kind is not str:
            value = float(value)
        elif isinstance(value, list):
            value = tuple(_decode_list(v) for v in value)
        kwargs[name] = value
    return cls(**kwargs)


def _decode_list(v):
    if isinstance(v, list):
        return tuple(_decode_list(x) for x in v)
    return float(v) if isinstance(v, str) and v in ("inf", "-inf", "nan") else v
