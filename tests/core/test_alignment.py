"""Alignment recovers a known time offset and mounting rotation."""

import numpy as np
from scipy.spatial.transform import Rotation

from app.core import rotations
from app.core.alignment import apply_mounting, estimate_heading, estimate_mounting, estimate_time_offset, shift_onto
from app.core.inertial import InertialRecording, SensorTrack
from app.core.motion import MarkerMotion, Provenance
from app.core.placements import AxisRule, MarkerPlacement, PlacementSet
from app.core.virtual_sensors import virtual_sensors

RATE = 120.0


def _virtual(n=2400, seed=0):
    """A body tumbling with random smooth motion, seen through three markers."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE
    freqs = rng.uniform(0.2, 1.5, size=(3, 3))
    phases = rng.uniform(0, 2 * np.pi, size=(3, 3))
    rotvec = np.stack([np.sin(np.outer(t, freqs[i]) + phases[i]).sum(axis=1) for i in range(3)], axis=1)
    rot = Rotation.from_rotvec(rotvec)
    pos = np.stack([0.3 * np.sin(np.outer(t, 4 * freqs[:, i]) + phases[:, i]).sum(axis=1) for i in range(3)], axis=1)
    local = {"O": [0, 0, 0], "X": [0.2, 0, 0], "Y": [0, 0.15, 0]}
    markers = np.stack([pos + rot.apply(np.tile(v, (n, 1))) for v in local.values()], axis=1)
    motion = MarkerMotion(markers, tuple(local), RATE, Provenance("synthetic", "test"))
    placement = MarkerPlacement("body", "", ("O",), (), AxisRule("x", ("O",), ("X",)),
                                AxisRule("y", ("O",), ("Y",)), (1.0, 0, 0, 0))
    return virtual_sensors(motion, PlacementSet("t", "markers", (placement,)))


def _as_real(virtual, mount: Rotation, heading: Rotation, start_s: float, rate=100.0, seed=1):
    """What a real sensor mounted with ``mount`` would record, starting at ``start_s``."""
    rng = np.random.default_rng(seed)
    v = virtual.sensor("body")
    t = np.arange(start_s, virtual.duration - 1.0, 1.0 / rate)
    from app.core.resample import at_times, slerp_at_times
    tv = virtual.times
    inv = mount.inv()
    acc = inv.apply(np.nan_to_num(at_times(v.acc, tv, t))) + rng.normal(0, 0.05, (t.size, 3))
    gyr = inv.apply(np.nan_to_num(at_times(v.gyr, tv, t))) + rng.normal(0, 0.01, (t.size, 3))
    q_v = Rotation.from_quat(slerp_at_times(v.quat, tv, t), scalar_first=True)
    quat = (heading * q_v * mount).as_quat(scalar_first=True)
    track = SensorTrack("body", acc=acc, gyr=gyr, mag=np.full_like(acc, np.nan), quat=quat)
    return InertialRecording((track,), rate, Provenance("fake real", "test"))


def test_recovers_time_offset_mounting_and_heading():
    virtual = _virtual()
    mount = Rotation.from_euler("xyz", [10, -25, 40], degrees=True)
    heading = Rotation.from_euler("z", 73, degrees=True)
    real = _as_real(virtual, mount, heading, start_s=3.217)
    found = estimate_time_offset(real, virtual, signal_kind="acc")
    assert abs(found.offset - 3.217) < 0.004 and found.score > 0.9
    assert abs(estimate_time_offset(real, virtual, signal_kind="gyr").offset - 3.217) < 0.004
    on_virtual = shift_onto(real, virtual, found.offset)
    quat, rms = estimate_mounting(on_virtual.sensor("body"), virtual.sensor("body"))
    with_rates, _ = estimate_mounting(on_virtual.sensor("body"), virtual.sensor("body"), with_rates=True)
    assert np.degrees((Rotation.from_quat(with_rates, scalar_first=True).inv() * mount).magnitude()) < 0.5
    assert np.degrees((Rotation.from_quat(quat, scalar_first=True).inv() * mount).magnitude()) < 0.5
    assert rms < 1.0
    aligned = apply_mounting(on_virtual.sensor("body"), quat)
    w = estimate_heading(aligned, virtual.sensor("body"))
    assert np.degrees((Rotation.from_quat(w, scalar_first=True).inv() * heading).magnitude()) < 0.5
    err = rotations.angle_between(aligned.quat, rotations.multiply(
        np.broadcast_to(heading.as_quat(scalar_first=True), aligned.quat.shape), virtual.sensor("body").quat))
    assert np.degrees(np.nanmax(err)) < 0.5


def test_shift_onto_leaves_frames_outside_the_real_recording_empty():
    virtual = _virtual(n=600)
    real = _as_real(virtual, Rotation.identity(), Rotation.identity(), start_s=1.0)
    shifted = shift_onto(real, virtual, 1.0)
    assert shifted.n_frames == virtual.n_frames
    assert np.isnan(shifted.sensor("body").acc[: int(RATE) - 1]).all()
    assert np.isfinite(shifted.sensor("body").acc[int(RATE) + 1: int(3 * RATE)]).all()


def _pair(seed=0, start_s=3.217):
    virtual = _virtual(seed=seed)
    mount = Rotation.from_euler("xyz", [10, -25, 40], degrees=True)
    return virtual, _as_real(virtual, mount, Rotation.from_euler("z", 73, degrees=True), start_s=start_s), mount


def test_offset_found_on_a_fit_window_is_relative_to_the_whole_take():
    virtual, real, _ = _pair()
    whole = estimate_time_offset(real, virtual, signal_kind="gyr").offset
    part = estimate_time_offset(real, virtual, signal_kind="gyr", window=slice(1200, 1800)).offset
    assert abs(whole - 3.217) < 0.004 and abs(part - 3.217) < 0.004
    assert abs(estimate_time_offset(real, virtual, signal_kind="gyr", window=slice(1200, 1800),
                                    max_lag_s=1.0).offset) <= 1.0  # the bound holds for the whole take


def test_two_folds_score_each_half_with_settings_from_the_other():
    from app.core.calibration import align_recordings
    virtual, real, mount = _pair()
    result = align_recordings(real, virtual, score=slice(600, 2000), max_lag_s=5.0)
    assert len(result.folds) == 2 and "two folds" in result.protocol
    assert all(abs(f.offset_s - 3.217) < 0.005 for f in result.folds)
    row = result.sensors[0]
    assert row.rms_pitch_deg < 1.0 and row.rms_roll_deg < 1.0 and row.mounting_change_deg < 1.0
    assert abs(row.mounting_deg - np.degrees(mount.magnitude())) < 1.0
    assert row.n_scored == 1400 and row.gyr_relative < 0.1 and row.spread_deg < 1.0


def test_fit_window_and_calibration_trial():
    from app.core.calibration import align_recordings
    virtual, real, mount = _pair()
    result = align_recordings(real, virtual, fit=slice(400, 1000), max_lag_s=5.0)
    assert len(result.folds) == 1 and result.sensors[0].n_scored == virtual.n_frames - 600 - np.isnan(
        shift_onto(real, virtual, result.offset_s).sensor("body").acc[:, 0]).sum()
    assert result.sensors[0].rms_roll_deg < 1.0
    other_virtual, other_real, _ = _pair(seed=3, start_s=1.5)  # another take, same strapping
    result = align_recordings(real, virtual, calibration=(other_real, other_virtual), max_lag_s=5.0)
    assert "calibration trial" in result.protocol and result.sensors[0].rms_pitch_deg < 1.0
    quat = result.mountings["body"]
    assert np.degrees((Rotation.from_quat(quat, scalar_first=True).inv() * mount).magnitude()) < 1.0


def test_agreeing_rates_recover_the_mounting_of_a_rigid_body():
    virtual, real, mount = _pair()
    on_virtual = shift_onto(real, virtual, 3.217)
    quat, _ = estimate_mounting(on_virtual.sensor("body"), virtual.sensor("body"), with_rates="agreeing")
    assert np.degrees((Rotation.from_quat(quat, scalar_first=True).inv() * mount).magnitude()) < 0.5


def test_windows_in_seconds_and_bad_windows():
    import pytest

    from app.core.calibration import align_recordings, window_frames
    assert window_frames((11.19, 20.74), 100.0, 2503) == slice(1119, 2074)
    assert window_frames((5.0, float("inf")), 100.0, 2503) == slice(500, 2503)
    with pytest.raises(ValueError, match="fewer than two frames"):
        window_frames((30.0, 40.0), 100.0, 2503)
    virtual, real, _ = _pair()
    with pytest.raises(ValueError, match="nothing is left to score"):
        align_recordings(real, virtual, score=slice(100, 200), fit=slice(0, 400))
    with pytest.raises(ValueError, match="share no sensor names"):
        align_recordings(real.renamed({"body": "other"}), virtual)
