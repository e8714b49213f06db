"""Which band estimator for the campaign: bias and coverage of Hann, Tukey and multitaper.

    python benchmarks/bench_band_estimator.py          # 12 speeds x 120 seeds (4 min of CPU)
    python benchmarks/bench_band_estimator.py --quick  # one speed (6 m/s) x 20 seeds (smoke test)

The records are those of the paper campaign's random cases (``campaigns/paper.toml``: base
vehicle, 150 s at 100 Hz, Gaussian road amplitudes, each speed's own wavelength band; the
campaign drops the first 7 slowest time constants) with the road's seed varied. The pitch
series is the linear model's response to each realised road
(:func:`porpoise.postproc.analysis.same_road_response`), which is the MuJoCo ride's to within
0.1 % in every band where no tyre lifts off (tests/test_same_road.py): the benchmark
measures the estimator, not the vehicle.

For each estimator it prints

- bias: the exact expected band mean square (each road line's variance through the
  estimator's spectral window, :meth:`BandEstimator.expected_band_ms`; no seed scatter) over
  the ensemble value of eq. (6) that the campaign compares with, minus 1, as mean and
  largest |bias| over speeds x bands, for pitch angle and acceleration; also against the
  road's own line power (the line spectrum a finite road holds: the estimator alone);
- coverage: the share of (seed, speed, band) whose 90 % chi-square interval, with the
  estimator's degrees of freedom (PSD-shape count / variance inflation), holds the ensemble
  value; overall and in the worst band;
- the Monte-Carlo mean of band RMS / ensemble per band (what a campaign of many seeds reads).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
from scipy import stats

from porpoise.models import load_vehicle, transmittance
from porpoise.postproc.analysis import (
    BandEstimator,
    Taper,
    ThirdOctaveBands,
    band_rms_from_function,
    pitch_psd,
    predict_band_rms,
    same_road_response,
    settling_time_s,
)
from porpoise.sim import CaseKind, load_campaign

ESTIMATORS = (
    BandEstimator(Taper.HANN),
    BandEstimator(Taper.TUKEY, tukey_alpha=0.1),
    BandEstimator(Taper.TUKEY, tukey_alpha=0.25),
    BandEstimator(Taper.TUKEY, tukey_alpha=0.5),
    BandEstimator(Taper.MULTITAPER, time_bandwidth=2.0),
    BandEstimator(Taper.MULTITAPER, time_bandwidth=4.0),
    BandEstimator(Taper.MULTITAPER, time_bandwidth=2.0, prewhiten=2),
    BandEstimator(Taper.MULTITAPER, time_bandwidth=4.0, prewhiten=2),
    BandEstimator(Taper.HANN, split_edges=True),
    BandEstimator(Taper.TUKEY, tukey_alpha=0.1, split_edges=True),
    BandEstimator(Taper.TUKEY, tukey_alpha=0.25, split_edges=True),
    BandEstimator(Taper.MULTITAPER, time_bandwidth=2.0, prewhiten=2, split_edges=True),
)
CONFIDENCE = 0.90
COVERAGE_MIN = 0.89  # the ">= 89 % for a nominal 90 %"


def _interval_holds(ms, truth, dof):
    """Whether the two-sided chi-square interval of the mean square holds the truth."""
    a = 1.0 - CONFIDENCE
    lo = ms * dof / stats.chi2.ppf(1.0 - a / 2.0, dof)
    hi = ms * dof / stats.chi2.ppf(a / 2.0, dof)
    return (truth >= lo) & (truth <= hi)


def measure_speed(case, bands, seeds):
    """Per estimator at one speed: exact expected band ms (pitch, acc), coverage, MC mean."""
    vehicle, speed = case.vehicle, case.speed_m_s
    fs = case.output_rate_hz
    t = np.arange(round(case.duration_s * fs)) / fs
    keep = t >= t[0] + settling_time_s(vehicle, 1.0)
    n = int(np.count_nonzero(keep))
    record_s = n / fs
    road0 = case.road()
    n_lo, n_hi = road0.band_cycles_m

    def in_band(f):
        nn = np.asarray(f) / speed
        return ((nn >= n_lo) & (nn <= n_hi)).astype(float)

    spectrum = case.spectrum
    ens_p = (
        band_rms_from_function(
            bands, lambda f: pitch_psd(vehicle, spectrum, f, speed) * in_band(f), n_sub=256
        )
        ** 2
    )
    ens_a = (
        band_rms_from_function(
            bands,
            lambda f: (2 * np.pi * f) ** 4 * pitch_psd(vehicle, spectrum, f, speed) * in_band(f),
            n_sub=256,
        )
        ** 2
    )
    # The road's line spectrum: line k at V k / L with variance P_k, through |T|^2.
    var_k = road0.line_variances_m2()
    f_k = np.arange(var_k.size) * speed / road0.length_m
    on = (var_k > 0.0) & (f_k < 0.5 * fs)
    f_k, var_p = f_k[on], var_k[on] * np.abs(transmittance(vehicle, f_k[on], speed)) ** 2
    var_a = var_p * (2 * np.pi * f_k) ** 4
    edges = bands.edges_hz
    which = np.searchsorted(edges, f_k, side="right") - 1
    ok = (which >= 0) & (which < bands.n_bands)
    line_p = np.bincount(which[ok], weights=var_p[ok], minlength=bands.n_bands)
    line_a = np.bincount(which[ok], weights=var_a[ok], minlength=bands.n_bands)
    fine = np.linspace(edges[0], edges[-1], 40000)
    shape = pitch_psd(vehicle, spectrum, fine, speed) * in_band(fine)
    out = {}
    for est in ESTIMATORS:
        out[est] = {
            "exp_p": est.expected_band_ms(bands, n, fs, f_k, var_p),
            "exp_a": est.expected_band_ms(bands, n, fs, f_k, var_a),
            "dof_p": est.dof(bands, fine, shape, record_s, n),
            "dof_a": est.dof(bands, fine, shape * fine**4, record_s, n),
            "cov_p": [],
            "cov_a": [],
            "rms_p": [],
            "ms_p": [],
        }
    for seed in seeds:
        road = replace(case, seed=seed).road()
        r = same_road_response(vehicle, road, speed, t, case.start_distance_m)
        for est, o in out.items():
            ms_p = est.band_ms(bands, r.pitch_rad[keep], fs)
            ms_a = est.band_ms(bands, r.pitch_acc_rad_s2[keep], fs)
            o["cov_p"].append(_interval_holds(ms_p, ens_p, o["dof_p"]))
            o["cov_a"].append(_interval_holds(ms_a, ens_a, o["dof_a"]))
            o["rms_p"].append(np.sqrt(ms_p / ens_p))
            o["ms_p"].append(ms_p / ens_p)
    for o in out.values():
        for k in ("cov_p", "cov_a", "rms_p", "ms_p"):
            o[k] = np.array(o[k])
    return {
        "ens_p": ens_p,
        "ens_a": ens_a,
        "line_p": line_p,
        "line_a": line_a,
        "est": out,
        "record_s": record_s,
        "n": n,
        "shape": (fine, shape),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="one speed (6 m/s) x 20 seeds")
    p.add_argument("--seeds", type=int, default=None, help="seeds per speed (default 120)")
    args = p.parse_args(argv)
    config = load_campaign("paper")
    first_model = next(iter(config.step_cases().values()))  # the same roads on every model
    cases = [
        c for c in first_model if c.kind is CaseKind.RANDOM and c.seed == config.random.seeds[0]
    ]
    if args.quick:
        cases = [c for c in cases if c.speed_m_s == 6.0]
    n_seeds = args.seeds or (20 if args.quick else 120)
    seeds = range(1000, 1000 + n_seeds)
    bands = ThirdOctaveBands.standard(config.postproc.band_lo_hz, config.postproc.band_hi_hz)
    t0 = time.perf_counter()
    per_speed = [measure_speed(c, bands, seeds) for c in cases]
    wall = time.perf_counter() - t0
    speeds = [c.speed_m_s for c in cases]
    np.set_printoptions(precision=1, suppress=True, linewidth=200)
    print(
        f"paper campaign's random records: {len(cases)} speed(s) "
        f"({speeds[0]:g}-{speeds[-1]:g} m/s) "
        f"x {n_seeds} seeds, {len(bands)} bands {bands.labels[0]}-{bands.labels[-1]} Hz, "
        f"nominal {100 * CONFIDENCE:g} % intervals ({wall:.0f} s)"
    )
    header = (
        f"{'estimator':40s} {'xi':>5s} | {'bias vs ensemble [%]':>25s} | "
        f"{'bias vs road lines [%]':>25s} | {'coverage [%]':>19s}"
    )
    sub = (
        f"{'':40s} {'':>5s} | {'pitch mean/max':>14s} {'acc max':>10s} | "
        f"{'pitch mean/max':>14s} {'acc max':>10s} | {'pitch':>6s} {'worst':>5s} {'acc':>6s}"
    )
    print(header)
    print(sub)
    rows = []
    for est in ESTIMATORS:
        bp = np.array([100 * (s["est"][est]["exp_p"] / s["ens_p"] - 1) for s in per_speed])
        ba = np.array([100 * (s["est"][est]["exp_a"] / s["ens_a"] - 1) for s in per_speed])
        lp = np.array([100 * (s["est"][est]["exp_p"] / s["line_p"] - 1) for s in per_speed])
        la = np.array([100 * (s["est"][est]["exp_a"] / s["line_a"] - 1) for s in per_speed])
        cp = np.concatenate([s["est"][est]["cov_p"] for s in per_speed])
        ca = np.concatenate([s["est"][est]["cov_a"] for s in per_speed])
        xi = est.variance_inflation(13603)
        rows.append((est, bp, ba, cp, ca))
        print(
            f"{est.label:40s} {xi:5.3f} | {np.mean(np.abs(bp)):6.2f} /{np.max(np.abs(bp)):6.1f} "
            f"{np.max(np.abs(ba)):10.1f} | {np.mean(np.abs(lp)):6.2f} /{np.max(np.abs(lp)):6.1f} "
            f"{np.max(np.abs(la)):10.1f} | {100 * cp.mean():6.1f} {100 * cp.mean(0).min():5.0f} "
            f"{100 * ca.mean():6.1f}"
        )
    ok = [r for r in rows if r[3].mean() >= COVERAGE_MIN and r[4].mean() >= COVERAGE_MIN]
    best = min(ok, key=lambda r: max(np.max(np.abs(r[1])), np.max(np.abs(r[2]))))[0] if ok else None
    print(
        "\nsmallest largest |bias| (pitch and acceleration) among those covering >= "
        f"{100 * COVERAGE_MIN:g} %: {best.label if best else 'none'}"
    )
    for est, bp, _, cp, _ in rows:
        if est in (ESTIMATORS[0], best):
            print(f"\n{est.label}: exact bias of pitch band mean square vs ensemble [%], per speed")
            print(f"{'V':>5s} " + " ".join(f"{lab:>6s}" for lab in bands.labels))
            for v, b in zip(speeds, bp, strict=True):
                print(f"{v:5g} " + " ".join(f"{x:6.1f}" for x in b))
            for key, what in (("ms_p", "mean square"), ("rms_p", "RMS")):
                mc = np.array([s["est"][est][key].mean(0) for s in per_speed])
                print(f"Monte-Carlo mean band {what} / ensemble, mean over speeds:")
                print("      " + " ".join(f"{x:6.3f}" for x in mc.mean(0)))
            print("coverage per band [%]:")
            print("      " + " ".join(f"{x:6.0f}" for x in 100 * cp.mean(0)))
    if best is not None:
        _record_needed(best, per_speed, speeds, bands)
    _target_origin(cases, bands)
    return 0


def _record_needed(est, per_speed, speeds, bands) -> None:
    """Record length for a +-10 % band RMS at 90 % with ``est``'s degrees of freedom."""
    z = stats.norm.ppf(0.5 + CONFIDENCE / 2.0)
    print(f"\n{est.label}: record needed for +-10 % band RMS at {100 * CONFIDENCE:g} % [s]")
    print(f"{'V':>5s} " + " ".join(f"{lab:>6s}" for lab in bands.labels))
    for v, s in zip(speeds, per_speed, strict=True):
        nu_per_s = s["est"][est]["dof_p"] / s["record_s"]
        need = (z / 0.10) ** 2 / (2.0 * nu_per_s)
        print(f"{v:5g} " + " ".join(f"{x:6.0f}" for x in need))


def _target_origin(cases, bands) -> None:
    """Where the +-10 % target comes from: what a band RMS must resolve in this study. Figs.
    3 and 7 are compared by where the band RMS has its local minima over speed; the
    paper's versions 1-5 are compared with the base vehicle band by band."""
    vehicle, spectrum = cases[0].vehicle, cases[0].spectrum
    speeds = np.unique([c.speed_m_s for c in cases])
    if speeds.size < 3:
        return
    rms = predict_band_rms(vehicle, spectrum, speeds, bands).pitch_rms_rad
    depth = []
    for j in range(len(bands)):
        x = rms[:, j]
        for i in range(1, speeds.size - 1):
            if x[i] < x[i - 1] and x[i] < x[i + 1]:
                depth.append(100.0 * (1.0 - x[i] / min(x[i - 1], x[i + 1])))
    depth = np.sort(depth)
    print(
        f"\nlocal minima of the linear pitch band RMS over the campaign's speeds: {depth.size}, "
        f"depth below the lower neighbour {depth.min():.0f}-{depth.max():.0f} % (median "
        f"{np.median(depth):.0f} %); {np.sum(depth >= 20.0)} of them >= 20 %"
    )
    parts = []
    for name in ("v1", "v2", "v3", "v4", "v5"):
        other = predict_band_rms(load_vehicle(name), spectrum, speeds, bands).pitch_rms_rad
        parts.append(f"{name} {100 * np.median(np.abs(other / rms - 1.0)):.0f} %")
    print("median |band RMS change| from the base vehicle over bands x speeds: " + ", ".join(parts))


if __name__ == "__main__":
    raise SystemExit(main())
