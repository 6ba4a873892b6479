"""JSON for results: numpy values made plain, and no NaN ever written (a missing quantity is null)."""

from __future__ import annotations

import json
import math
from pathlib import Path

from .errors import OutputError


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
