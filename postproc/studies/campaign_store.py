"""Between the results store and the analysis: the rides of a campaign in, derived results out.

:func:`analyse_cases` reads each case's series from ``results.h5`` by its key and hands them,
with the case's typed description (:class:`~porpoise.sim.Case`: vehicle, speed, input
frequency and amplitude or random road, settle time) and the campaign's
:class:`~porpoise.sim.PostprocSpec`, to :func:`~porpoise.postproc.analysis.compare_harmonic`
and :func:`~porpoise.postproc.analysis.compare_random`. Nothing of the campaign is parsed back
from the store's JSON; the store gives only what the rides produced.

:func:`write_derived` adds, per case, a ``derived`` group (steady-state fit or band RMS with
confidence intervals, against the linear model) and a campaign-level ``/summary`` group with
one dataset per column of ``summary.csv``; see ``docs/results_hdf5.md``.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass

import h5py
import numpy as np

from porpoise.models import Mode
from porpoise.sim import Case, CaseKind, PostprocSpec, ResultsStore

from ..analysis import (
    CampaignAnalysis,
    HarmonicTable,
    LiftOffRecord,
    ThirdOctaveBands,
    case_metrics,
    compare_harmonic,
    compare_random,
    overall_metrics,
    path_deviation_m,
)
from .parallel import PostPool

__all__ = ["StartedAnalysis", "analyse_cases", "start_analysis", "write_derived"]

_SERIES = ("t_s", "pitch_rad", "pitch_acc_rad_s2", "bounce_m", "road_m")


def _liftoff(attrs: dict) -> LiftOffRecord:
    """What the ride recorded of its tyres (the store's ``liftoff`` attribute, JSON)."""
    lo = json.loads(attrs["liftoff"])
    return LiftOffRecord(
        share_off_ground=np.asarray(lo["share_off_ground"]),
        longest_flight_s=np.asarray(lo["longest_flight_s"]),
        min_tyre_force_n=np.asarray(lo["min_tyre_force_n"]),
        max_tyre_force_n=np.asarray(lo["max_tyre_force_n"]),
    )


def analyse_cases(
    store: ResultsStore, cases: list[Case], spec: PostprocSpec, pool=None
) -> CampaignAnalysis:
    """Compare the stored rides of ``cases`` (in this order) with the linear model.

    Parameters
    ----------
    store : ResultsStore
        Holds every case of ``cases`` in ``results.h5``.
    cases : list of Case
        From :meth:`~porpoise.sim.CampaignConfig.cases` or one step of
        :meth:`~porpoise.sim.CampaignConfig.step_cases`.
    spec : PostprocSpec
        Third-octave range, confidence level, Welch segment.
    pool : PostPool, optional
        Where the cases are read and compared (:func:`start_analysis`); default here.

    Raises
    ------
    KeyError
        If a case is not in the store.
    """
    return start_analysis(store, cases, spec, pool).result()


@dataclass(frozen=True)
class StartedAnalysis:
    """:func:`analyse_cases` under way: its chunks' futures, in case order."""

    futures: tuple
    vehicles: dict
    confidence: float
    point_contact: bool = True
    exact_geometry: bool | None = False

    def result(self) -> CampaignAnalysis:
        """The analysis (waits for every chunk; raises what a chunk raised)."""
        rows, randoms, versions = [], [], Counter()
        for future in self.futures:
            table, random, counts = future.result()
            if table is not None:
                rows.append(table)
            randoms += random
            versions.update(counts)
        return CampaignAnalysis(
            vehicles=self.vehicles,
            harmonic=HarmonicTable.concatenate(rows) if rows else None,
            random=randoms,
            confidence=self.confidence,
            point_contact=self.point_contact,
            exact_geometry=self.exact_geometry,
            code_versions=dict(versions),
        )


#: Chunks per pool worker: the workers also run the linear study and render figures, so
#: several chunks each keep both busy to the end.
_CHUNKS_PER_WORKER = 4


def analysed_vehicles(cases: list[Case], vehicles=None) -> dict:
    """Name -> Vehicle of what an analysis of ``cases`` is of: the cases' own vehicles, in case
    order, or ``vehicles`` (Vehicle objects) where the cases name none (a campaign of lift-off
    onset searches only has no cases, but its vehicles)."""
    named: dict = {}
    for case in cases:
        named.setdefault(case.vehicle.name, case.vehicle)
    return named or {v.name: v for v in (vehicles or ())}


def start_analysis(
    store: ResultsStore, cases: list[Case], spec: PostprocSpec, pool=None, vehicles=None
) -> StartedAnalysis:
    """Start :func:`analyse_cases`: with a ``pool``
    (:class:`~porpoise.postproc.studies.parallel.PostPool`) of several workers, contiguous
    chunks of the cases are read and compared there, each worker reading the shards itself
    (in its own process: h5py serialises every call of one process, and the report's thread
    writing ``results.h5`` holds it for seconds); otherwise all here, now. The numbers do not
    depend on where (the same function on the same cases, the tables joined in order).

    ``vehicles``: see :func:`analysed_vehicles`."""
    vehicles = analysed_vehicles(cases, vehicles)
    if pool is None or pool.workers == 1:  # here, now (PostPool.submit without workers)
        futures = (PostPool(None).submit(_compare, store, cases, spec),)
    else:
        n = max(1, min(len(cases), _CHUNKS_PER_WORKER * pool.workers))
        bounds = np.linspace(0, len(cases), n + 1).round().astype(int)
        reader = (store.out_dir, store.verified_shards())
        futures = tuple(
            pool.submit(_compare_chunk, reader, cases[i:j], spec)
            for i, j in zip(bounds[:-1], bounds[1:], strict=True)
        )
    point = all(
        c.mode is Mode.RIG or (c.mode is Mode.DRIVE and not c.drive.wheel_radius) for c in cases
    )
    return StartedAnalysis(futures, vehicles, spec.confidence, point, _exact_geometry(cases))


def _exact_geometry(cases: list[Case]) -> bool | None:
    """:attr:`CampaignAnalysis.exact_geometry` of ``cases`` (one model's)."""
    if any(c.mode is Mode.DRIVE and c.drive.drive_at_ground for c in cases):
        return None
    return any(
        c.mode is Mode.FIALA or (c.mode is Mode.DRIVE and c.drive.horizontal_forces) for c in cases
    )


def _compare_chunk(reader, cases, spec):
    """:func:`_compare` in a worker of the pool, on a store that trusts the shards the
    report's process verified (each still checked against its file's current stat)."""
    out_dir, verified = reader
    return _compare(ResultsStore(out_dir, verified=verified), cases, spec)


def _compare(store: ResultsStore, cases: list[Case], spec: PostprocSpec):
    """(HarmonicTable of the harmonic cases or None, list of RandomCase, {code version: rides})
    of ``cases``."""
    bands = ThirdOctaveBands.standard(spec.band_lo_hz, spec.band_hi_hz)
    rows: list[HarmonicTable] = []
    randoms = []
    # A travelling mode's position: how far it strays from the path its road is fed along.
    travelling = bool(cases) and all(c.mode is not Mode.RIG for c in cases)
    names = _SERIES + (("position_m",) if travelling else ())
    stored = store.read_cases(
        [c.key for c in cases], names=names, attrs=("liftoff", "code_version")
    )
    versions: Counter = Counter()
    for case, (attrs, series) in zip(cases, stored, strict=True):
        versions[str(attrs["code_version"])] += 1
        t, pitch = series["t_s"], series["pitch_rad"]
        if case.kind is CaseKind.HARMONIC:
            rows.append(
                compare_harmonic(
                    case.key,
                    case.vehicle,
                    case.speed_m_s,
                    case.input_frequency_hz,
                    case.amplitude_m,
                    t,
                    pitch,
                    case.settle_s,
                    _liftoff(attrs),
                    series["bounce_m"],
                    start=case.start.value,
                    branch=case.branch.value,
                    road_front_m=series["road_m"][:, 0],
                    path_deviation_m=path_deviation_m(
                        t,
                        series["position_m"],
                        case.speed_m_s,
                        case.start_distance_m,
                        case.vehicle.a,
                    )
                    if travelling
                    else None,
                )
            )
        else:
            randoms.append(
                compare_random(
                    case.key,
                    case.vehicle,
                    case.road(),
                    case.speed_m_s,
                    t,
                    pitch,
                    series["pitch_acc_rad_s2"],
                    bands,
                    spec.confidence,
                    spec.welch_segment_s,
                    _liftoff(attrs),
                    spectrum=case.spectrum,
                    start_distance_m=case.start_distance_m,
                    # The road at every MuJoCo step, picked as the ride picks its output.
                    oversample=round(1.0 / (case.timestep_s * case.output_rate_hz)),
                )
            )
    return (HarmonicTable.concatenate(rows) if rows else None), randoms, dict(versions)


def _fresh_group(f: h5py.File, key: str) -> h5py.Group:
    g = f["cases"][key]
    if "derived" in g:
        del g["derived"]
    return g.create_group("derived")


def write_derived(f: h5py.File, an: CampaignAnalysis) -> None:
    """Add derived results per case and the ``/summary`` table to an open results file."""
    h = an.harmonic
    if h is not None:
        coexisting = h.coexisting
        for i, key in enumerate(h.key):
            d = _fresh_group(f, key)
            d.attrs["sim_amplitude_rad"] = h.sim_amplitude_rad[i]
            d.attrs["sim_phase_rad"] = h.sim_phase_rad[i]
            d.attrs["sim_half_range_rad"] = h.sim_half_range_rad[i]
            d.attrs["steady"] = bool(h.steady[i])
            d.attrs["lin_amplitude_rad"] = h.lin_amplitude_rad[i]
            d.attrs["lin_phase_rad"] = h.lin_phase_rad[i]
            d.attrs["amplitude_ratio"] = h.amplitude_ratio[i]
            d.attrs["phase_error_deg"] = h.phase_error_deg[i]
            d.attrs["share_off_ground"] = h.share_off_ground[i]
            d.attrs["longest_flight_s"] = h.longest_flight_s[i]
            d.attrs["min_force_ratio"] = h.min_force_ratio[i]
            d.attrs["max_force_ratio"] = h.max_force_ratio[i]
            d.attrs["lin_force_ratio"] = h.lin_force_ratio[i]
            d.attrs["lifted"] = bool(h.lifted[i])
            d.attrs["sim_peak_rad"] = h.sim_peak_rad[i]
            d.attrs["bounce_amplitude_m"] = h.bounce_amplitude_m[i]
            d.attrs["strobe_spread"] = h.strobe_spread[i]
            d.attrs["sim_drift"] = h.sim_drift[i]
            d.attrs["path_lag_wavelengths"] = h.path_lag_wavelengths[i]
            d.attrs["bounce_drift"] = h.bounce_drift[i]
            d.attrs["periodic"] = bool(h.periodic[i])
            d.attrs["coexisting"] = bool(coexisting[i])
    for c in an.random:
        d = _fresh_group(f, c.key)
        d.attrs["record_s"] = c.record_s
        d.attrs["bands_hz"] = json.dumps(list(c.bands.labels))
        for name in (
            "sim_pitch_rms_rad",
            "lin_pitch_rms_rad",
            "sim_acc_rms_rad_s2",
            "lin_acc_rms_rad_s2",
            "pitch_ci_lo",
            "pitch_ci_hi",
            "acc_ci_lo",
            "acc_ci_hi",
            "dof",
            "required_record_s",
            "psd_freq_hz",
            "sim_pitch_psd",
            "lin_pitch_psd",
            "same_road_pitch_rms_rad",
            "same_road_acc_rms_rad_s2",
            "pitch_ratio_same_road",
        ):
            d.create_dataset(name, data=getattr(c, name))
        d.create_dataset("band_centre_hz", data=c.bands.centre_hz)
        d.attrs["lifted"] = c.lifted
        d.attrs["band_estimator"] = c.estimator
    rows = case_metrics(an)
    s = f.require_group("summary")
    if rows:
        for name in rows[0].as_row():
            values = [getattr(r, name) for r in rows]
            data = (
                np.array(values, dtype=h5py.string_dtype())
                if isinstance(values[0], str)
                else np.array(values)
            )
            s.create_dataset(name, data=data)
    m = overall_metrics(an)
    s.attrs["overall"] = json.dumps(m.__dict__, default=float)
    s.attrs["confidence"] = an.confidence
