"""Geometric filtering of the road by a rigid wheel: the disc envelope (centre path) of a profile.

A rigid disc of radius R rolling on h(s) has its centre at
``c(s) = max_{|u| <= R} [h(s + u) + sqrt(R^2 - u^2)]``; the effective road of that wheel is
``c(s) - R`` (a grey-scale dilation of the profile by a half-disc). Short wavelengths whose
curvature exceeds 1/R are bridged (a 1 mm harmonic needs lambda < 2 pi sqrt(A R), 0.14 m for
R = 0.5 m), so the filtering depends on amplitude as well as wavelength.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .harmonic import HarmonicRoad

__all__ = ["WheelContact", "WheelPath", "disc_envelope", "harmonic_disc_gain", "wheel_path"]


def disc_envelope(height_m, spacing_m: float, radius_m: float) -> np.ndarray:
    """Effective road of a rigid disc, c(s) - R, on the samples' grid.

    Parameters
    ----------
    height_m : (n,) array_like
        Profile heights [m] on a regular grid.
    spacing_m : float
        Grid spacing [m], > 0.
    radius_m : float
        Disc radius [m], >= 0 (0 returns the profile).

    Returns
    -------
    (n,) ndarray
        max over grid offsets |u| <= R of h(s + u) + sqrt(R^2 - u^2) - R [m]; near the ends
        only the offsets that stay on the grid count. The maximum is over grid points, so it
        is low by at most the height change of the profile over half a spacing.
    """
    h = np.asarray(height_m, dtype=float)
    if not (math.isfinite(spacing_m) and spacing_m > 0.0):
        raise ValueError(f"spacing_m = {spacing_m!r} is out of range; allowed: > 0 m")
    if not (math.isfinite(radius_m) and radius_m >= 0.0):
        raise ValueError(f"radius_m = {radius_m!r} is out of range; allowed: >= 0 m")
    out = h.copy()
    n_off = int(math.floor(radius_m / spacing_m))
    for j in range(1, min(n_off, h.size - 1) + 1):
        lift = math.sqrt(radius_m * radius_m - (j * spacing_m) ** 2) - radius_m
        np.maximum(out[:-j], h[j:] + lift, out=out[:-j])
        np.maximum(out[j:], h[:-j] + lift, out=out[j:])
    return out


@dataclass(frozen=True)
class WheelPath:
    """Where a wheel of radius R touches the road, at given distances of its centre.

    Attributes
    ----------
    distance_m : (n,) ndarray
        Distance s of the wheel centre along the road [m] (world x).
    centre_m : (n,) ndarray
        Height of the disc centre c(s) [m] (the envelope); the road h(s) for a point (R = 0).
    slope : (n,) ndarray
        dc/ds [1]; by the envelope theorem the road slope at the contact point.
    offset_m : (n,) ndarray
        Contact point ahead of the centre, u* [m] (0 for a point follower).
    radius_m : float
        R [m].
    """

    distance_m: np.ndarray
    centre_m: np.ndarray
    slope: np.ndarray
    offset_m: np.ndarray
    radius_m: float

    @property
    def surface_m(self) -> np.ndarray:
        """Effective road c(s) - R [m] (the road itself for a point follower)."""
        return self.centre_m - self.radius_m

    @property
    def contact_m(self) -> tuple[np.ndarray, np.ndarray]:
        """Contact point (x, z) [m]: (s + u*, c - sqrt(R^2 - u*^2)), on the road."""
        u = self.offset_m
        return self.distance_m + u, self.centre_m - np.sqrt(self.radius_m**2 - u * u)

    @property
    def normal(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit vector (x, z) from the contact point to the centre, (-u*, sqrt(R^2 - u*^2))/R."""
        u = self.offset_m
        r = self.radius_m
        if r == 0.0:  # a point follower pushes vertically
            return np.zeros_like(u), np.ones_like(u)
        return -u / r, np.sqrt(r * r - u * u) / r


def _domain(road) -> tuple[float, float]:
    length = getattr(road, "length_m", None)
    return (0.0, float(length)) if length is not None else (-math.inf, math.inf)


def wheel_path(road, distance_m, radius_m: float, spacing_m: float = 0.005) -> WheelPath:
    """Contact geometry of a rigid disc (``radius_m`` > 0) or a point follower (0) on ``road``.

    Shorthand for ``WheelContact(road, radius_m, min(s), max(s), spacing_m).at(s)``.
    """
    s = np.asarray(distance_m, dtype=float)
    return WheelContact(road, radius_m, float(s.min()), float(s.max()), spacing_m).at(s)


#: Centre positions per wavelength at which :func:`harmonic_disc_gain` samples the envelope.
_GAIN_SAMPLES = 512


def harmonic_disc_gain(amplitude_m: float, wavelength_m: float, radius_m: float) -> float:
    """First harmonic of a rigid disc's effective road on a sine, over the sine's amplitude.

    A disc of radius R on h(s) = A sin(2 pi s / lambda) has the effective road c(s) - R
    (:class:`WheelContact`): periodic with the road's wavelength, symmetric about each crest
    and trough, so its first harmonic is g A sin(2 pi s / lambda) with a real g (no phase
    shift), plus a mean lift and higher harmonics. A linear vehicle on such discs answers at the
    input frequency as to a road of amplitude g A: its amplitude at that frequency is g |T| A.
    g -> 1 for lambda >> R (the disc follows the road); g < 1 once the disc cannot reach the
    troughs, which it first bridges at lambda = 2 pi sqrt(A R) (curvature A (2 pi / lambda)^2
    = 1 / R); for lambda << sqrt(A R) it rests near the crests and g -> 0.

    Parameters
    ----------
    amplitude_m : float
        A [m], >= 0 (0 gives 1: a flat road has nothing to filter).
    wavelength_m : float
        lambda [m], > 0.
    radius_m : float
        R [m], >= 0 (0, a point follower, gives 1).

    Returns
    -------
    float
        g [1], in (0, 1] up to the discretisation: the envelope sampled at 512 centre
        positions per wavelength on a search grid of lambda / 1024 (tests/test_drive.py:
        within 1e-8 of the offset curve's closed form where the disc never bridges, within
        2e-5 of a brute-force disc where it does).
    """
    for name, value, lo in (("amplitude_m", amplitude_m, 0.0), ("radius_m", radius_m, 0.0)):
        if not (math.isfinite(value) and value >= lo):
            raise ValueError(f"{name} = {value!r} is out of range; allowed: >= 0 m")
    if not (math.isfinite(wavelength_m) and wavelength_m > 0.0):
        raise ValueError(f"wavelength_m = {wavelength_m!r} is out of range; allowed: > 0 m")
    if radius_m == 0.0 or amplitude_m == 0.0:
        return 1.0
    lam = float(wavelength_m)
    # The sine from whole wavelengths before the disc's reach, so no flat run-in is in it.
    start = -lam * math.ceil(radius_m / lam + 2.0)
    road = HarmonicRoad(lam, float(amplitude_m), start_m=start)
    s = np.arange(_GAIN_SAMPLES) * (lam / _GAIN_SAMPLES)
    surface = WheelContact(road, radius_m, 0.0, lam, lam / 1024).at(s).surface_m
    # sin coefficient of one whole period (the cosine one vanishes by symmetry).
    b1 = 2.0 * float(np.mean(surface * np.sin(2.0 * np.pi * s / lam)))
    return b1 / float(amplitude_m)


class WheelContact:
    """Contact geometry of a rigid disc or a point follower over [lo_m, hi_m] of a road.

    The disc's centre height is c(s) = max_|u|<=R [h(s + u) + sqrt(R^2 - u^2)]. It is found on a
    grid of ``spacing_m``: the best grid offset, refined by a parabola through its neighbours
    and evaluated on the exact road (``road.height_m``, ``road.slope``), so c and dc/ds = h'(s+u*)
    are exact at the grid points up to the refinement; between grid points c is a cubic
    Hermite of (c, dc/ds) and u* linear, except in cells where the contact jumps between crests
    (> 2 samples): there c is the higher of the two circle arcs about the cell's contact points,
    so the corner of the envelope is kept. Only offsets |u| <= R s_max / sqrt(1 + s_max^2) (+2
    samples) are searched, s_max the largest sampled road slope: an interior maximum has
    h'(s + u) = u / sqrt(R^2 - u^2). Offsets off the road's domain ([0, length_m]) do not count.
    A point follower (R = 0) evaluates the road directly at the query distances.

    Parameters
    ----------
    road : roads.Road
    radius_m : float
        R [m], >= 0.
    lo_m, hi_m : float
        Range of centre distances that :meth:`at` will be asked for [m].
    spacing_m : float
        Search grid [m], > 0.
    """

    def __init__(self, road, radius_m: float, lo_m: float, hi_m: float, spacing_m: float = 0.005):
        if not (math.isfinite(radius_m) and radius_m >= 0.0):
            raise ValueError(f"radius_m = {radius_m!r} is out of range; allowed: >= 0 m")
        if not (math.isfinite(spacing_m) and spacing_m > 0.0):
            raise ValueError(f"spacing_m = {spacing_m!r} is out of range; allowed: > 0 m")
        self.road, self.radius_m, self.spacing_m = road, float(radius_m), float(spacing_m)
        if self.radius_m > 0.0:
            self._grid(lo_m, hi_m)

    def _grid(self, lo_m: float, hi_m: float) -> None:
        road, r, dx = self.road, self.radius_m, self.spacing_m
        lo_dom, hi_dom = _domain(road)
        g0 = math.floor(lo_m / dx) - 1
        n_g = math.ceil(hi_m / dx) + 2 - g0
        n_pad = int(math.ceil(r / dx))
        x = np.arange(g0 - n_pad, g0 + n_g + n_pad) * dx
        on = (x >= lo_dom) & (x <= hi_dom)
        h = np.full(x.shape, -np.inf)
        h[on] = road.height_m(x[on])
        s_max = float(np.max(np.abs(np.diff(h[on])))) / dx if np.count_nonzero(on) > 1 else 0.0
        u_max = r * s_max / math.sqrt(1.0 + s_max * s_max) + 2.0 * dx
        n_off = min(n_pad, int(math.ceil(u_max / dx)))
        best = np.full(n_g, -np.inf)
        best_j = np.zeros(n_g, dtype=np.intp)
        for j in range(-n_off, n_off + 1):
            f = h[n_pad + j : n_pad + j + n_g] + math.sqrt(r * r - (j * dx) ** 2)
            better = f > best
            best[better] = f[better]
            best_j[better] = j
        # Parabola through the best offset and its neighbours (sub-grid contact point).
        cols = np.arange(n_g) + n_pad

        def objective(j):
            return h[cols + j] + np.sqrt(np.maximum(r * r - (j * dx) ** 2, 0.0))

        inner = np.abs(best_j) < n_off
        fm, fp = objective(best_j - 1), objective(best_j + 1)
        curv = fm - 2.0 * best + fp
        shift = np.zeros(n_g)
        ok = inner & np.isfinite(fm) & np.isfinite(fp) & (curv < 0.0)
        shift[ok] = np.clip(0.5 * (fm[ok] - fp[ok]) / curv[ok], -0.5, 0.5)
        grid_s = x[n_pad : n_pad + n_g]
        cx = np.clip(grid_s + np.clip((best_j + shift) * dx, -r, r), lo_dom, hi_dom)
        u = cx - grid_s
        self._s0, self._u, self._pz = float(grid_s[0]), u, road.height_m(cx)
        self._c = self._pz + np.sqrt(r * r - u * u)
        self._dc = road.slope(cx)

    def at(self, distance_m) -> WheelPath:
        """Contact geometry at centre distances ``distance_m`` (n,) [m] within [lo_m, hi_m]."""
        s = np.asarray(distance_m, dtype=float)
        r, dx = self.radius_m, self.spacing_m
        if r == 0.0:
            return WheelPath(s, self.road.height_m(s), self.road.slope(s), np.zeros_like(s), r)
        c, dc, u = self._c, self._dc, self._u
        t = (s - self._s0) / dx
        i = np.clip(np.floor(t).astype(np.intp), 0, c.size - 2)
        t -= i
        # Cubic Hermite of (c, c') between grid points; u* linear.
        h00, h10 = (1 + 2 * t) * (1 - t) ** 2, t * (1 - t) ** 2
        h01, h11 = t * t * (3 - 2 * t), t * t * (t - 1)
        cs = h00 * c[i] + h01 * c[i + 1] + dx * (h10 * dc[i] + h11 * dc[i + 1])
        d00, d10, d11 = 6 * t * (t - 1), (1 - t) * (1 - 3 * t), t * (3 * t - 2)
        ds = d00 * (c[i] - c[i + 1]) / dx + d10 * dc[i] + d11 * dc[i + 1]
        us = (1 - t) * u[i] + t * u[i + 1]
        # Where the contact jumps between crests inside a cell (the disc bridges a trough) c has
        # a corner: there c is the higher of the two arcs about the cells' contact points.
        jump = np.flatnonzero(np.abs(u[i + 1] - u[i]) > 2.0 * dx)
        if jump.size:
            sj, ij = s[jump], i[jump]
            arcs = []
            for k in (ij, ij + 1):
                off = np.clip(k * dx + self._s0 + u[k] - sj, -r, r)
                arcs.append((self._pz[k] + np.sqrt(r * r - off * off), off))
            first = arcs[0][0] >= arcs[1][0]
            off = np.where(first, arcs[0][1], arcs[1][1])
            cs[jump] = np.where(first, arcs[0][0], arcs[1][0])
            ds[jump] = off / np.sqrt(np.maximum(r * r - off * off, 1e-300))
            us[jump] = off
        return WheelPath(s, cs, ds, us, r)
