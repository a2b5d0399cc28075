"""Device ids proposed a body place by matching the units to virtual sensors."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from app.core.device_matching import duplicate_units, propose_mapping
from app.core.inertial import InertialRecording, SensorTrack
from app.core.motion import Provenance


def _recording(tracks, name="t"):
    return InertialRecording(tuple(tracks), 100.0, Provenance(name, "test"))


def _tumbling(name, seed, n=1500):
    """A sensor turning with its own smooth random rates (distinct |ω| per seed)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 100.0
    rotvec = np.stack([np.sin(t * rng.uniform(0.3, 2.0) + rng.uniform(0, 6)) * rng.uniform(0.5, 1.5)
                       for _ in range(3)], axis=1)
    rot = Rotation.from_rotvec(rotvec)
    quat = rot.as_quat(scalar_first=True)
    gyr = np.gradient(rotvec, 1 / 100.0, axis=0)  # stand-in rate signal, only |ω| and ĝ matter here
    acc = rot.inv().apply(np.tile([0, 0, 9.81], (n, 1)))
    return SensorTrack(name, acc=acc, gyr=gyr, mag=np.full((n, 3), np.nan), quat=quat)


def test_units_get_the_place_whose_signals_they_follow_and_duplicates_none():
    places = ["hip", "left_lower_leg", "right_lower_leg"]
    virtual = _recording([_tumbling(p, k) for k, p in enumerate(places)], "virtual")
    mount = Rotation.from_euler("xyz", [30, -50, 120], degrees=True)
    real_tracks = []
    for device, place in (("B", "right_lower_leg"), ("A", "hip"), ("C", "left_lower_leg")):
        v = virtual.sensor(place)
        real_tracks.append(SensorTrack(device, acc=mount.inv().apply(np.array(v.acc)), gyr=mount.inv().apply(np.array(v.gyr)),
                                       mag=v.mag, quat=(Rotation.from_quat(v.quat, scalar_first=True)
                                                        * mount).as_quat(scalar_first=True)))
    real_tracks.append(SensorTrack("D", acc=real_tracks[0].acc, gyr=real_tracks[0].gyr, mag=real_tracks[0].mag,
                                   quat=real_tracks[0].quat))
    real = _recording(real_tracks, "real")
    assert duplicate_units(real) == {"D": "B"}
    proposed = {m.device: m.place for m in propose_mapping(real, virtual)}
    assert proposed == {"B": "right_lower_leg", "A": "hip", "C": "left_lower_leg"}


@pytest.mark.data
def test_the_neura_units_are_placed_as_the_dataset_documents(shared_data):
    from app.io.loader import load_motion, sensors_of
    from app.io.xsens.trial import load_device_mapping
    walk = shared_data / "xsens" / "neura_sparse_walk"
    real = load_motion(walk)
    virtual = sensors_of(load_motion(walk / "S02-Trial-Walk-1-vicon.c3d"))
    documented = load_device_mapping("neura_sparse")
    assert duplicate_units(real) == {"00B40C49": "00B40C44", "00B40C4A": "00B40C47"}
    proposed = {m.device: m.place for m in propose_mapping(real, virtual)}
    assert proposed == documented  # all nine units with a virtual counterpart, shank and ankle units apart
