# SPDX-License-Identifier: MIT
"""Scenario loading, validation errors, cameras and the simulated truth."""
from __future__ import annotations

import copy
import csv

import numpy as np
import pytest

import irtrack
from conftest import PAPER, run_cli


def test_load_and_dict_round_trip(paper):
    d = paper.to_dict()
    assert d["scenario"]["seed"] == paper.seed
    assert d["satellites"][0]["id"] == "sat1"
    again = irtrack.Scenario.from_dict(d)
    # The same scenario: the same values, the same truth.
    assert again.to_dict() == d
    a = irtrack.simulate(paper)["events"]["events"]["impact"]
    b = irtrack.simulate(again)["events"]["events"]["impact"]
    assert a == b


def test_bad_value_raises_with_key_path(paper):
    d = copy.deepcopy(paper.to_dict())
    d["vehicle"]["burn_time_s"] = -5.0
    with pytest.raises(irtrack.ScenarioError) as info:
        irtrack.Scenario.from_dict(d)
    assert "vehicle.burn_time_s" in str(info.value)
    assert isinstance(info.value, ValueError)


def test_misspelt_key_is_named(paper):
    d = copy.deepcopy(paper.to_dict())
    d["vehicle"]["burn_tme_s"] = d["vehicle"].pop("burn_time_s")
    with pytest.raises(irtrack.ScenarioError, match="burn_time_s"):
        irtrack.Scenario.from_dict(d, name="my_dict")


def test_unsupported_value_type_is_a_type_error(paper):
    d = copy.deepcopy(paper.to_dict())
    d["vehicle"]["burn_time_s"] = object()
    with pytest.raises(TypeError, match="vehicle.burn_time_s"):
        irtrack.Scenario.from_dict(d)


def test_missing_file_names_it(tmp_path):
    path = tmp_path / "nope.yaml"
    with pytest.raises(irtrack.Error, match="nope.yaml"):
        irtrack.Scenario.load(str(path))


def test_cameras_match_the_cli_cameras_yaml(paper, cli_dataset):
    cameras = paper.cameras
    assert list(cameras) == paper.camera_ids == ["sat1", "sat2"]
    cli_cameras = irtrack.read_cameras(str(cli_dataset / "cameras.yaml"))
    for camera_id, camera in cameras.items():
        other = cli_cameras[camera_id]
        assert camera.has_pose and other.has_pose
        np.testing.assert_allclose(camera.position_ecef_m, other.position_ecef_m, rtol=1e-12)
        r = camera.cam_from_ecef
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
        assert (camera.width_px, camera.height_px) == (other.width_px, other.height_px)
        assert camera.psf_sigma_px == other.psf_sigma_px > 0
        assert camera.gain_e_per_dn == other.gain_e_per_dn > 0
        assert camera.sensor == other.sensor
    with pytest.raises(KeyError, match="sat1, sat2"):
        paper.camera("sat3")


def test_simulate_equals_cli_trajectory_and_tracks(paper, tmp_path):
    out = tmp_path / "sim"
    run_cli("simulate", str(PAPER), "--out", str(out))
    truth = irtrack.simulate(paper)
    cli = np.genfromtxt(out / "truth" / "trajectory.csv", delimiter=",", names=True, dtype=None,
                        encoding="utf-8")
    traj = truth["trajectory"]
    assert len(traj) == len(cli)
    for name in ("t_s", "x_m", "y_m", "z_m", "vx_mps", "vz_mps", "lat_deg", "alt_m", "mass_kg"):
        # The CSV holds 8-12 significant digits.
        np.testing.assert_allclose(traj[name], cli[name], rtol=1e-7, atol=1e-6, err_msg=name)
    assert list(traj["phase"]) == list(cli["phase"])
    for camera_id, track in truth["tracks"].items():
        with open(out / camera_id / "track.csv") as f:
            rows = list(csv.DictReader(f))
        assert len(rows) == len(track)
        assert [int(r["frame"]) for r in rows] == list(track["frame"])
        assert [r["visible"] in ("1", "yes", "true") for r in rows] == list(track["visible"])
        seen = track["visible"]
        np.testing.assert_allclose(track["u_px"][seen], [float(r["u_px"]) for r, s in zip(rows, seen) if s],
                                   rtol=1e-9)
    events = truth["events"]["events"]
    assert events["launch"]["t_s"] == 0.0
    assert 0 < events["burnout"]["t_s"] < events["apogee"]["t_s"] < events["impact"]["t_s"]
    boost = traj["phase"] == "boost"
    assert traj["t_s"][boost].max() <= events["burnout"]["t_s"] + 1e-9
