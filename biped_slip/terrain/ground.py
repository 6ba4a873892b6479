"""The ground under the robot: a piecewise-flat height profile.

The ground is 0 m high before its first edge; from ``edges[i]`` on (x in metres, the direction of
running) it is ``heights[i]`` high. A blind controller does not read it: only the simulated world
does (contact events, the stance foot's height), and the figures draw it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ParameterError

#: A random ground's heights change this many times at most (a 100-step run needs about 100).
MAX_RANDOM_EDGES = 100_000


@dataclass(frozen=True)
class Ground:
    """A piecewise-flat ground (SI units).

    Attributes
    ----------
    edges : tuple of float
        [m] strictly increasing x where the height changes.
    heights : tuple of float
        [m] the height from each edge on (0 before the first edge).
    """

    edges: tuple = ()
    heights: tuple = ()
    _x: np.ndarray = field(init=False, repr=False, compare=False)  # the edges, for searchsorted
    _h: np.ndarray = field(init=False, repr=False, compare=False)  # 0, then the heights

    def __post_init__(self):
        try:
            edges = tuple(float(x) for x in self.edges)
            heights = tuple(float(h) for h in self.heights)
        except (TypeError, ValueError):
            raise ParameterError(
                f"ground edges {self.edges!r} and heights {self.heights!r}: numbers [m], one height per edge"
            ) from None
        if len(edges) != len(heights):
            raise ParameterError(f"ground: {len(edges)} edges but {len(heights)} heights; one height per edge")
        if not all(math.isfinite(v) for v in edges + heights):
            raise ParameterError(f"ground edges {edges} m and heights {heights} m: they must be finite")
        if any(b <= a for a, b in zip(edges, edges[1:])):
            raise ParameterError(f"ground edges {edges} m: they must increase strictly")
        object.__setattr__(self, "edges", edges)
        object.__setattr__(self, "heights", heights)
        object.__setattr__(self, "_x", np.array(edges))
        object.__setattr__(self, "_h", np.array((0.0,) + heights))

    def check_start(self) -> None:
        """A clear error unless the ground is at 0 m under and behind the first stance foot (x <= 0),
        where a run starts: the robot stands at its touchdown there."""
        for x, h in zip(self.edges, self.heights):
            if x <= 0.0 and h != 0.0:
                raise ParameterError(
                    f"ground edge at x = {x:g} m with height {h:g} m: a run starts with its stance foot at "
                    "x = 0 on the ground at 0 m, so the ground must be 0 m high for x <= 0 (edges at x > 0)"
                )

    @property
    def flat(self) -> bool:
        """Whether the ground is 0 m high everywhere."""
        return not any(self.heights)

    def height(self, x: float) -> float:
        """The ground's height [m] at ``x`` [m] (an edge belongs to the height after it)."""
        return float(self._h[np.searchsorted(self._x, x, side="right")])

    def heights_at(self, x) -> np.ndarray:
        """:meth:`height` at every point of the array ``x`` [m]."""
        return self._h[np.searchsorted(self._x, np.asarray(x, float), side="right")]

    def outline(self, x_min: float, x_max: float) -> tuple[np.ndarray, np.ndarray]:
        """(x, y) [m] of the ground's outline between ``x_min`` and ``x_max``, for drawing (vertical
        faces at the edges)."""
        inside = [x for x in self.edges if x_min < x < x_max]
        xs, ys = [x_min], [self.height(x_min)]
        for x in inside:
            xs += [x, x]
            ys += [ys[-1], self.height(x)]
        xs.append(x_max)
        ys.append(ys[-1])
        return np.array(xs), np.array(ys)

    def to_dict(self) -> dict:
        """The ground as JSON (what :meth:`from_dict` and a ground file read)."""
        return {"edges": list(self.edges), "heights": list(self.heights)}

    @classmethod
    def from_dict(cls, data) -> "Ground":
        """A ground from ``{"edges": [...], "heights": [...]}`` [m] (None: flat)."""
        if data is None:
            return FLAT
        shape = 'a ground is {"edges": [x, ...], "heights": [h, ...]} in metres'
        if not isinstance(data, dict) or set(data) - {"edges", "heights"}:
            raise ParameterError(shape)
        edges, heights = data.get("edges", ()), data.get("heights", ())
        if not (isinstance(edges, (list, tuple)) and isinstance(heights, (list, tuple))):
            raise ParameterError(f"{shape}; got edges {edges!r}, heights {heights!r}")
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (*edges, *heights)):
            raise ParameterError(f"{shape}: every edge and height a number; got edges {edges!r}, heights {heights!r}")
        return cls(tuple(edges), tuple(heights))


FLAT = Ground()


def colon_pairs(spec: str, meaning: str) -> list[tuple[float, float]]:
    """``A1:B1,A2:B2,...`` as [(A1, B1), ...]; a malformed item is a ParameterError that quotes
    ``spec`` and says what it should be (``meaning``)."""
    pairs = []
    for item in str(spec).split(","):
        parts = item.split(":")
        try:
            if len(parts) != 2:
                raise ValueError
            pairs.append((float(parts[0]), float(parts[1])))
        except ValueError:
            raise ParameterError(f"{spec!r}: {meaning}") from None
    return pairs


def parse_ground(spec: str) -> Ground:
    """The ground ``X1:H1,X2:H2,...`` [m]: the height becomes Hi from x = Xi on."""
    pairs = colon_pairs(spec, "--ground is a list X1:H1,X2:H2,... of an x [m] and the height [m] from there on")
    return Ground(tuple(x for x, _ in pairs), tuple(h for _, h in pairs))


def random_ground(amplitude: float, seed: int, spacing: float, length: float, start: float | None = None) -> Ground:
    """A ground whose height is drawn anew, uniform in [-``amplitude``, ``amplitude``] [m], every
    ``spacing`` [m] (a stride length) from ``start`` (default: one spacing) to ``length`` [m]; the same
    ``seed``, the same ground (numpy's PCG64)."""
    if not (math.isfinite(amplitude) and amplitude >= 0):
        raise ParameterError(f"--ground-random {amplitude!r} m: a height amplitude >= 0")
    if not (math.isfinite(spacing) and spacing > 0):
        raise ParameterError(f"random ground spacing {spacing!r} m: it must be > 0")
    if not (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0):
        raise ParameterError(f"random ground seed {seed!r}: an integer >= 0")
    start = spacing if start is None else float(start)
    n = int(math.ceil(max(length - start, 0.0) / spacing)) + 1
    if n > MAX_RANDOM_EDGES:
        raise ParameterError(f"a random ground of {n} heights: at most {MAX_RANDOM_EDGES}")
    rng = np.random.default_rng(seed)
    heights = rng.uniform(-amplitude, amplitude, n)
    return Ground(tuple(start + spacing * np.arange(n)), tuple(heights))


def load_ground(path) -> Ground:
    """A ground file: JSON ``{"edges": [x, ...], "heights": [h, ...]}`` [m]."""
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except OSError as exc:
        raise ParameterError(f"ground file {p}: cannot be read ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise ParameterError(f"ground file {p}: not JSON ({exc.msg}, line {exc.lineno})") from None
    return Ground.from_dict(data)
