"""Measured road: a height profile read from a CSV of distance [m] and height [m].

File format (:func:`read_profile_csv`)
--------------------------------------
One point a line, two columns: distance s [m], height h [m], separated by a comma or by
whitespace. Blank lines and lines starting with ``#`` are skipped; the first other line may
be a header (it is one if none of its values is a number and one holds a letter: ``0;0`` is a
bad line 1, not a header). Distances must increase strictly; every
value must be a finite number; at least 2 points. Anything else raises
:class:`RoadFileError` naming the file, the line and the value.

The road (:class:`MeasuredRoad`)
--------------------------------
The road starts at the file's first point: road distance = file distance - first distance
(so a file in chainage 1000..2800 m gives a road on [0, 1800] m; ``file_start_m`` keeps the
offset). Heights are used as they are (no detrending: subtract a mean or a grade yourself).

The road is the not-a-knot cubic spline through the measured points, held on a uniform
grid: if the file's steps are uniform (all within 1e-6 of their median) and no other
``spacing_m`` is asked for, the grid is the file's own points; otherwise the spline through
the file's points is evaluated on a uniform grid of ``spacing_m`` (default: the median step,
adjusted so that the grid ends on the last point) and the road is the spline through that
grid. Resampling does not low-pass: a ``spacing_m`` coarser than the file's steps aliases
the wavelengths shorter than 2 ``spacing_m``. :meth:`MeasuredRoad.slope` is the derivative
of the same spline as :meth:`MeasuredRoad.height_m`.
"""

from __future__ import annotations

import hashlib
import math
import numbers
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .base import Road
from .random_road import check_on_road

__all__ = ["MeasuredRoad", "RoadFileError", "read_profile_csv", "write_profile_csv"]

_UNIFORM_RTOL = 1e-6


class RoadFileError(ValueError):
    """A road profile file that cannot be read as distance [m], height [m] pairs."""


def read_profile_csv(path) -> tuple[np.ndarray, np.ndarray, str]:
    """Read a profile CSV (format in the module docstring).

    Returns
    -------
    distance_m : (n,) ndarray
        Distances as in the file [m], strictly increasing.
    height_m : (n,) ndarray
        Heights [m].
    sha256 : str
        Hex SHA-256 of the file's bytes (the bytes that were parsed).
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise RoadFileError(f"{path}: cannot read road profile ({exc.strerror})") from None
    digest = hashlib.sha256(data).hexdigest()
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise RoadFileError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    dist, height = [], []
    seen_candidate = False
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        cells = [c.strip() for c in line.split(",")] if "," in line else line.split()
        values = _numbers(cells)
        if (
            not seen_candidate
            and all(_number(c) is None for c in cells)
            and any(ch.isalpha() for ch in line)
        ):
            seen_candidate = True  # a header line, e.g. "distance_m,height_m"
            continue
        seen_candidate = True
        if len(cells) != 2:
            raise RoadFileError(
                f"{path}:{lineno}: expected 2 values (distance [m], height [m]), "
                f"got {len(cells)}: {line!r}"
            )
        if values is None:
            bad = next(c for c in cells if _number(c) is None)
            raise RoadFileError(f"{path}:{lineno}: value {bad!r} is not a number")
        for name, value in zip(("distance", "height"), values, strict=True):
            if not math.isfinite(value):
                raise RoadFileError(
                    f"{path}:{lineno}: {name} = {value!r} is not finite; allowed: finite [m]"
                )
        if dist and not values[0] > dist[-1]:
            raise RoadFileError(
                f"{path}:{lineno}: distance = {values[0]!r} m does not increase "
                f"(previous point: {dist[-1]!r} m); distances must increase strictly"
            )
        dist.append(values[0])
        height.append(values[1])
    if len(dist) < 2:
        raise RoadFileError(f"{path}: {len(dist)} point(s); a road profile needs at least 2")
    return np.array(dist), np.array(height), digest


def write_profile_csv(path, distance_m, height_m) -> None:
    """Write distance [m] and height [m] (both (n,) array_like) as a CSV with a header.

    Values are written with 17 significant digits, so reading them back is exact.
    """
    s = np.asarray(distance_m, dtype=float)
    h = np.asarray(height_m, dtype=float)
    if s.ndim != 1 or s.shape != h.shape:
        raise ValueError(
            f"distance_m and height_m must be (n,) arrays of one length; got {s.shape}, {h.shape}"
        )
    np.savetxt(
        path,
        np.column_stack([s, h]),
        fmt="%.17g",
        delimiter=",",
        header="distance_m,height_m",
        comments="",
    )


def _number(cell: str) -> float | None:
    try:
        return float(cell)
    except ValueError:
        return None


def _numbers(cells: list[str]) -> list[float] | None:
    values = [_number(c) for c in cells]
    return None if any(v is None for v in values) else values


@dataclass(frozen=True)
class MeasuredRoad(Road):
    """A road from a measured profile CSV, on [0, L] with L = last - first distance [m].

    Parameters
    ----------
    path : str or Path
        The CSV file (format in the module docstring). Read once, at construction.
    spacing_m : float or None
        Spacing [m] of the uniform grid, > 0 and <= L; None (default) keeps the file's
        points if they are uniform, else uses their median step (see module docstring).

    Attributes
    ----------
    sha256 : str
        Hex SHA-256 of the file's content, to key results on.
    length_m : float
        Road length L [m] (the last grid point).
    file_start_m : float
        First distance in the file [m] (road distance 0).
    n_file_points : int
        Points read from the file.
    grid_spacing_m : float
        Spacing of the uniform grid used [m].
    grid_rule : str
        "file points", "median step" or "requested spacing" (how the grid was chosen).
    """

    path: str | Path
    spacing_m: float | None = None

    def __post_init__(self) -> None:
        if self.spacing_m is not None and not (
            isinstance(self.spacing_m, numbers.Real)
            and not isinstance(self.spacing_m, bool)
            and math.isfinite(self.spacing_m)
            and self.spacing_m > 0.0
        ):
            raise ValueError(
                f"spacing_m = {self.spacing_m!r} is out of range; allowed: > 0 m, or None"
            )
        s_file, h_file, digest = read_profile_csv(self.path)
        s = s_file - s_file[0]
        span = float(s[-1])
        steps = np.diff(s)
        median = float(np.median(steps))
        uniform = bool(np.all(np.abs(steps - median) <= _UNIFORM_RTOL * median))
        if self.spacing_m is not None and self.spacing_m > span:
            raise ValueError(
                f"spacing_m = {self.spacing_m!r} is out of range; allowed: <= the road "
                f"length {span!r} m of {self.path}"
            )
        from scipy.interpolate import CubicSpline  # where used: it takes ~1 s to import

        if self.spacing_m is None and uniform:
            grid, h, dx, rule = s, h_file, span / (s.size - 1), "file points"
        else:
            if self.spacing_m is None:
                rule = "median step"
                n = max(1, round(span / median))
                dx = span / n
                grid = np.linspace(0.0, span, n + 1)
            else:
                rule = "requested spacing"
                dx = float(self.spacing_m)
                grid = dx * np.arange(math.floor(span / dx * (1.0 + 1e-12)) + 1)
            h = CubicSpline(s, h_file)(grid)
        state = {
            "sha256": digest,
            "length_m": float(grid[-1]),
            "file_start_m": float(s_file[0]),
            "n_file_points": int(s_file.size),
            "grid_spacing_m": float(dx),
            "grid_rule": rule,
            "_grid": (grid, np.asarray(h, dtype=float)),
            "_spline": CubicSpline(grid, h),
        }
        for name, value in state.items():
            object.__setattr__(self, name, value)

    def samples(self) -> tuple[np.ndarray, np.ndarray]:
        """The uniform grid of the road: distance (n,) [m] from 0 and height (n,) [m]."""
        return self._grid[0].copy(), self._grid[1].copy()

    def height_m(self, distance_m):
        """Road height h(s) [m] at distance(s) s in [0, L] [m]; same shape as ``distance_m``."""
        return self._spline(self._on_road(distance_m))

    def slope(self, distance_m):
        """Road slope dh/ds [m/m] at distance(s) s in [0, L] [m], derivative of the spline."""
        return self._spline(self._on_road(distance_m), 1)

    def _on_road(self, distance_m) -> np.ndarray:
        return check_on_road(distance_m, self.length_m, f"MeasuredRoad({self.path})")

    def to_attrs(self) -> dict:
        return {
            "kind": "measured",
            "path": str(Path(self.path).resolve()),
            "sha256": self.sha256,
            "length_m": self.length_m,
            "file_start_m": self.file_start_m,
            "n_file_points": self.n_file_points,
            "spacing_m": self.grid_spacing_m,
            "grid_rule": self.grid_rule,
            "interpolation": "not-a-knot cubic spline",
        }
