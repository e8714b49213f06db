"""Many vehicles per MuJoCo model: the batch model, its layout, and rides packed into it."""

import dataclasses

import mujoco
import numpy as np
import pytest

from porpoise.models import (
    DrivenAxles,
    DriveOptions,
    Mode,
    batch_prefix,
    build_model,
    build_model_batch,
    element_names,
    load_vehicle,
)
from porpoise.roads import HarmonicRoad, RandomRoad
from porpoise.sim import RideConfig, RideDivergedError, run_rides
from porpoise.sim.batch import BatchLayout


@pytest.fixture(scope="module")
def base():
    return load_vehicle("base")


MODES = [
    (Mode.RIG, DriveOptions()),
    (Mode.DRIVE, DriveOptions(wheel_radius=True, horizontal_forces=True)),
    (Mode.FIALA, DriveOptions(driven_axles=DrivenAxles.BOTH)),
]


@pytest.mark.parametrize(("mode", "drive"), MODES)
def test_batch_model_is_n_prefixed_vehicles(base, mode, drive):
    single = build_model(base, mode=mode, drive=drive)
    batch = build_model_batch([base, load_vehicle("v2"), base], mode=mode, drive=drive)
    names = element_names(mode, drive)
    for kind, obj, count in (
        ("joint", mujoco.mjtObj.mjOBJ_JOINT, batch.njnt),
        ("actuator", mujoco.mjtObj.mjOBJ_ACTUATOR, batch.nu),
        ("sensor", mujoco.mjtObj.mjOBJ_SENSOR, batch.nsensor),
    ):
        got = tuple(mujoco.mj_id2name(batch, obj, i) for i in range(count))
        want = tuple(batch_prefix(i) + n for i in range(3) for n in names[kind])
        assert got == want, kind
    for field in ("nq", "nv", "nu", "na", "nmocap", "nuserdata", "nsensordata"):
        assert getattr(batch, field) == 3 * getattr(single, field), field
    # Each vehicle keeps its own parameters: v2's chassis in the middle.
    assert batch.body(f"{batch_prefix(1)}chassis").subtreemass[0] == pytest.approx(
        load_vehicle("v2").m, rel=1e-12
    )


def test_layout_round_trip_and_refusal(base):
    single = build_model(base, mode=Mode.FIALA)
    batch = build_model_batch([base] * 4, mode=Mode.FIALA)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    layout = BatchLayout(single, batch, 4, spec)
    own = np.random.default_rng(1).normal(size=(4, 7, layout.width))
    own[:, :, 0] = 3.0  # the shared time
    packed = layout.pack(own)
    assert packed.shape == (7, layout.batch_width)
    assert np.array_equal(layout.unpack(packed), own)
    # A model whose vehicles are not n copies of the one-vehicle structure is refused.
    with pytest.raises(ValueError, match="QPOS"):
        BatchLayout(single, batch, 3, spec)
    with pytest.raises(ValueError, match="sensor"):
        BatchLayout.sensors(build_model(base), build_model_batch([base] * 2), 3)


@pytest.mark.parametrize(("mode", "drive"), MODES)
def test_packed_rides_equal_rides_alone(base, mode, drive):
    # Five rides, three per model: two models, the second padded with a copy of its first.
    # Durations and statistics windows differ (as a campaign's speeds do): the shorter
    # rides are stepped on with the longest and cut at their own end.
    v2 = load_vehicle("v2")
    configs = [
        RideConfig(veh, HarmonicRoad.from_frequency(f, speed, 0.015), speed, duration,
                   stats_start_s=start, mode=mode, drive=drive)
        for veh, f, speed, duration, start in (
            (base, 1.79, 12.0, 3.0, 1.0), (v2, 1.2, 4.0, 2.5, 0.5), (base, 2.5, 8.0, 3.0, 1.2),
            (v2, 1.79, 12.0, 2.0, 1.0), (base, 1.0, 2.0, 2.7, 0.3))
    ]  # fmt: skip
    packed = run_rides(configs, nthread=2, vehicles_per_model=3)
    # One model per ride, one data per thread stepping all of them: each ride is its own
    # (the Fiala plugin re-reads its vehicle when its data meets another model).
    alone = run_rides(configs, nthread=2, vehicles_per_model=1)
    own = [run_rides([c], nthread=1)[0] for c in configs]  # each ride truly alone
    for a, b in zip(alone, own, strict=True):
        assert a.config == b.config and a.t_s.size == b.t_s.size
        assert a.stop == b.stop and a.liftoff.to_attrs() == b.liftoff.to_attrs()
        assert np.array_equal(a.pitch_rad, b.pitch_rad)
        assert np.array_equal(a.final_state, b.final_state)
    # Nothing couples the vehicles of a model: the same arithmetic, bit for bit here (the
    # promise is round-off; a solver that mixed the vehicles' dofs would break it).
    for a, b in zip(packed, alone, strict=True):
        for key, value in a.datasets().items():
            np.testing.assert_allclose(value, b.datasets()[key], rtol=0, atol=1e-12, err_msg=key)
        np.testing.assert_allclose(a.final_state, b.final_state, rtol=0, atol=1e-12)
        assert a.liftoff.to_attrs() == b.liftoff.to_attrs()


def test_rides_in_concurrent_threads_are_their_own(base):
    # The ride engine keeps its chunk arrays per thread from ride to ride (sim.ride
    # _thread_scratch): rides of different sizes in two Python threads at once (rollouts
    # release the GIL) must not write into each other's arrays.
    from concurrent.futures import ThreadPoolExecutor

    def rides(n, f):
        road = HarmonicRoad.from_frequency(f, 8.0, 0.015)
        return run_rides([RideConfig(base, road, 8.0, 2.0)] * n, nthread=1, vehicles_per_model=n)

    jobs = [(3, 1.79), (1, 2.5), (2, 1.2), (3, 0.8)] * 2
    alone = [rides(n, f) for n, f in jobs]
    with ThreadPoolExecutor(2) as pool:
        together = list(pool.map(lambda job: rides(*job), jobs))
    for a, b in zip(alone, together, strict=True):
        for x, y in zip(a, b, strict=True):
            assert np.array_equal(x.pitch_rad, y.pitch_rad)
            assert np.array_equal(x.final_state, y.final_state)


def test_continued_rides_in_a_pack(base):
    # Sweep continuation through a batch: the final states are the rides' own layout.
    road = HarmonicRoad.from_frequency(1.79, 12.0, 0.015)
    first = run_rides([RideConfig(base, road, 12.0, 2.0)] * 3, vehicles_per_model=3)
    states = [r.final_state for r in first]
    again = run_rides([RideConfig(base, road, 12.0, 2.0)] * 3, initial_states=states,
                      vehicles_per_model=3)  # fmt: skip
    alone = run_rides([RideConfig(base, road, 12.0, 2.0)], initial_states=states[:1])
    np.testing.assert_allclose(again[2].pitch_rad, alone[0].pitch_rad, rtol=0, atol=1e-15)


def test_a_diverging_ride_fails_alone(base):
    # A diverging vehicle stops its whole model; its pack-mates are run again one per model
    # and keep their results, the diverging ride gets its own error.
    stiff = dataclasses.replace(base, front=dataclasses.replace(base.front, tyre_stiffness_n_m=5e9))
    road = RandomRoad.paper(3, length_m=200.0)
    configs = [
        RideConfig(v, road, 10.0, 2.0, timestep_s=5e-3, start_distance_m=5.0)
        for v in (base, stiff, base)
    ]
    out = run_rides(configs, vehicles_per_model=3, errors="return")
    assert isinstance(out[1], RideDivergedError)
    alone = run_rides([configs[0]], vehicles_per_model=1)[0]
    assert np.array_equal(out[0].pitch_rad, alone.pitch_rad)
    assert np.array_equal(out[2].pitch_rad, alone.pitch_rad)
    with pytest.raises(RideDivergedError):
        run_rides(configs, vehicles_per_model=3)
    with pytest.raises(ValueError, match="vehicles_per_model"):
        run_rides(configs[:1], vehicles_per_model=0)
