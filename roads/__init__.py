"""What the vehicle drives on.

- :class:`Road`: the interface (height and slope at any distance, wheel inputs at speed V).
- :class:`HarmonicRoad`: sine road, amplitude and wavelength, or frequency at a speed.
- :class:`RoadSpectrum`, :class:`IsoClass`: the paper's eq. (6) PSD and ISO 8608 classes,
  with the spatial-to-temporal conversion at speed V.
"""

from .base import Road
from .harmonic import DEFAULT_AMPLITUDE_M, HarmonicRoad
from .iso8608 import PAPER_GD0_M3, IsoClass, RoadSpectrum

__all__ = ["DEFAULT_AMPLITUDE_M", "PAPER_GD0_M3", "HarmonicRoad", "IsoClass", "Road", "RoadSpectrum"]
