"""Geometric filtering of the road by a rigid wheel: the disc envelope (centre path) of a profile.

A rigid disc of radius R rolling on h(s) has its centre at
``c(s) = max_{|u| <= R} [h(s + u) + sqrt(R^2 - u^2)]``; the effective road of that wheel is
``c(s) - R`` (a grey-scale dilation of the profile by a half-disc). Short wavelengths whose
curvature exceeds 1/R are bridged (a 1 mm harmonic needs lambda < 2 pi sqrt(A R), 0.14 m for
R = 0.5 m), so the filtering depends on amplitude as well as wavelength.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["disc_envelope"]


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
