"""What the post-processing needs of a campaign's records, checked before its first ride.

The rides of a campaign are analysed only after all of them have run; an input the analysis
cannot use would crash the report then, and again on every rerun. :func:`check_postprocessing`
refuses such a campaign at once (``CampaignConfigError``: file, key, value, what is allowed):

- a third-octave range (``postproc.band_lo_hz`` .. ``band_hi_hz``) that holds no band's
  nominal centre: every case's analysis is in those bands;
- Welch segments (``postproc.welch_segment_s``) whose line spacing 1 / T is coarser than the
  lowest band's centre frequency: the random roads' PSD (Fig. 7) would have no line below
  1 / T, none at all in a 0.2-10 Hz figure for T < 0.1 s;
- a random ride whose record, after the transient the analysis drops
  (:func:`~porpoise.postproc.analysis.settling_time_s` at 1 Hz), is too short for the
  periodogram to put a frequency line in its narrowest third-octave band (the lowest): the
  record must last at least 1 / (that band's width), 8.6 s for the 0.5 Hz band.

The harmonic fit's needs (4 periods of the lowest input in the steady window, inputs below
the output Nyquist frequency) and the names are checked by :mod:`porpoise.sim` itself.
"""

from __future__ import annotations

import math

from porpoise.sim import CampaignConfig, CampaignConfigError

from ..analysis import ThirdOctaveBands, settling_time_s

__all__ = ["check_postprocessing"]


def check_postprocessing(config: CampaignConfig) -> None:
    """Raise ``CampaignConfigError`` if the report could not analyse the campaign's rides."""
    p = config.postproc
    try:
        bands = ThirdOctaveBands.standard(p.band_lo_hz, p.band_hi_hz)
    except ValueError:
        raise CampaignConfigError(
            f"{config.source}: postproc.band_lo_hz = {p.band_lo_hz!r} .. band_hi_hz = "
            f"{p.band_hi_hz!r} holds no third-octave band's nominal centre (.., 0.5, 0.63, "
            "0.8, 1, 1.25, .. Hz); allowed: a range holding at least one"
        ) from None
    r = config.random
    if r is None:
        return
    lowest_hz = float(bands.centre_hz[0])
    if p.welch_segment_s * lowest_hz < 1.0 - 1e-9:
        least = math.ceil(100.0 / lowest_hz) / 100.0
        raise CampaignConfigError(
            f"{config.source}: postproc.welch_segment_s = {p.welch_segment_s!r} puts the "
            f"random roads' PSD lines {1.0 / p.welch_segment_s:.3g} Hz apart, coarser than the "
            f"lowest band ({bands.labels[0]} Hz): its PSD would have no line there; allowed: "
            f"postproc.welch_segment_s >= {least:g} s (1 / {lowest_hz:.4g} Hz)"
        )
    width = bands.upper_hz - bands.lower_hz
    narrowest = int(width.argmin())
    need_s = 1.0 / float(width[narrowest])
    for v in config.vehicles:
        settle = settling_time_s(v, 1.0)
        # The kept record is the samples at t >= settle: up to one output period shorter.
        record = r.duration_s - settle - 1.0 / config.output_rate_hz
        if record < need_s:
            least = math.ceil(10.0 * (settle + need_s + 1.0 / config.output_rate_hz)) / 10.0
            raise CampaignConfigError(
                f"{config.source}: random.duration_s = {r.duration_s!r} leaves a record of "
                f"{max(record, 0.0):.3g} s after the {settle:.3g} s the analysis drops as the "
                f"transient of vehicle {v.name}; the {bands.labels[narrowest]} Hz band "
                f"({width[narrowest]:.3g} Hz wide) needs {need_s:.3g} s; allowed: "
                f"random.duration_s >= {least:g} (or a higher postproc.band_lo_hz)"
            )
