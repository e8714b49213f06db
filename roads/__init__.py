"""What the vehicle drives on.

- :class:`Road`: the interface (height and slope at any distance, wheel inputs at speed V).
- :class:`HarmonicRoad`: sine road, amplitude and wavelength, or frequency at a speed.
- :class:`RoadSpectrum`, :class:`IsoClass`: the paper's eq. (6) PSD and ISO 8608 classes,
  with the spatial-to-temporal conversion at speed V.
- :class:`RandomRoad`: one seeded realisation of a :class:`RoadSpectrum` on [0, L], band
  limited in wavelength (:class:`Amplitudes`: random phase or Gaussian);
  :func:`wavelength_band_m` gives the band a speed range sees in a frequency band,
  :func:`band_variance_m2` the variance of a spectrum over a band, :func:`ride_length_m`
  the road a ride of duration T at speed V needs.
- :func:`disc_envelope`, :func:`wheel_path` -> :class:`WheelPath`, :class:`WheelContact`: the
  geometric filtering of a road by a rigid wheel and where it touches (drive mode);
  :func:`harmonic_disc_gain`: what that filtering leaves of a sine at its own wavelength.
- How a ride meets its road: :class:`Start` and :func:`started_road`, :class:`RampedRoad`
  (faded in over a half-cosine ramp), :class:`SplicedRoad` and :func:`sweep_continuation`
  (a phase-continuous frequency sweep).
- :class:`MeasuredRoad`: a measured profile from a CSV of distance [m], height [m]
  (:func:`read_profile_csv`, :func:`write_profile_csv`, :class:`RoadFileError`).
"""

from .base import Road
from .envelope import WheelContact, WheelPath, disc_envelope, harmonic_disc_gain, wheel_path
from .harmonic import DEFAULT_AMPLITUDE_M, HarmonicRoad
from .iso8608 import PAPER_GD0_M3, IsoClass, RoadSpectrum
from .profile import MeasuredRoad, RoadFileError, read_profile_csv, write_profile_csv
from .random_road import (
    DEFAULT_MAX_WAVELENGTH_M,
    Amplitudes,
    RandomRoad,
    band_variance_m2,
    ride_length_m,
    wavelength_band_m,
)
from .transitions import RampedRoad, SplicedRoad, Start, started_road, sweep_continuation

__all__ = [
    "DEFAULT_MAX_WAVELENGTH_M",
    "DEFAULT_AMPLITUDE_M",
    "PAPER_GD0_M3",
    "Amplitudes",
    "HarmonicRoad",
    "IsoClass",
    "MeasuredRoad",
    "RampedRoad",
    "RandomRoad",
    "Road",
    "RoadFileError",
    "RoadSpectrum",
    "SplicedRoad",
    "Start",
    "WheelContact",
    "WheelPath",
    "band_variance_m2",
    "disc_envelope",
    "harmonic_disc_gain",
    "read_profile_csv",
    "ride_length_m",
    "started_road",
    "sweep_continuation",
    "wavelength_band_m",
    "wheel_path",
    "write_profile_csv",
]
