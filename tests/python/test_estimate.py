# SPDX-License-Identifier: MIT
"""irtrack.estimate and irtrack.evaluate against `irtrack estimate` / `evaluate`."""
from __future__ import annotations

import math

import numpy as np
import pytest

import irtrack
from conftest import run_cli

# Keys whose values are wall times, not results.
TIMING_KEYS = {"run_time_s", "solve_time_s", "time_s", "estimate_time_s"}


def assert_same_tree(a, b, path="") -> int:
    """Recursively equal; numbers to 1e-9 relative. Returns how many numbers were compared."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{path}: keys {sorted(set(a) ^ set(b))}"
        return sum(assert_same_tree(a[k], b[k], f"{path}.{k}") for k in a if k not in TIMING_KEYS)
    if isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), path
        return sum(assert_same_tree(x, y, f"{path}[{i}]") for i, (x, y) in enumerate(zip(a, b)))
    if isinstance(a, bool) or not isinstance(a, (int, float)):
        assert a == b, f"{path}: {a!r} != {b!r}"
        return 0
    if math.isnan(a):
        assert math.isnan(b), path
    else:
        assert b == pytest.approx(a, rel=1e-9, abs=1e-300), f"{path}: {a!r} != {b!r}"
    return 1


def cli_inputs(directory):
    cameras = irtrack.read_cameras(str(directory / "cameras.yaml"))
    tracks = {c: irtrack.read_tracks(str(directory / c / "tracks.csv")) for c in cameras}
    burnouts = [irtrack.read_burnout(str(directory / c / "burnout.yaml")) for c in cameras]
    return cameras, tracks, burnouts


def test_estimate_equals_cli_estimate_yaml(cli_estimate_dir):
    scenario = irtrack.Scenario.load(str(cli_estimate_dir / "scenario.yaml"))
    cameras, tracks, burnouts = cli_inputs(cli_estimate_dir)
    est = irtrack.estimate(tracks, scenario, cameras=cameras, burnout=burnouts)
    assert est.usable, est.failure
    cli = irtrack._irtrack._load_yaml(str(cli_estimate_dir / "estimate.yaml"))
    compared = assert_same_tree(est.to_dict(), cli)
    assert compared > 50
    # The arrays are the dict's numbers.
    assert est.state.shape == (6,) and est.covariance.shape == (6, 6)
    np.testing.assert_allclose(est.covariance, est.covariance.T, rtol=1e-12)
    assert np.all(np.linalg.eigvalsh(est.covariance) > 0)


def test_paper_method_and_window(cli_estimate_dir):
    scenario = irtrack.Scenario.load(str(cli_estimate_dir / "scenario.yaml"))
    cameras, tracks, burnouts = cli_inputs(cli_estimate_dir)
    run_cli("estimate", str(cli_estimate_dir), "--method", "paper", "--window", "first:200")
    est = irtrack.estimate(tracks, scenario, cameras=cameras, burnout=burnouts, method="paper",
                           window="first:200")
    cli = irtrack._irtrack._load_yaml(str(cli_estimate_dir / "estimate_paper.yaml"))
    assert_same_tree(est.to_dict(), cli)
    with pytest.raises(ValueError, match="subpixel or paper"):
        irtrack.estimate(tracks, scenario, method="fast")
    with pytest.raises(irtrack.ScenarioError, match="window"):
        irtrack.estimate(tracks, scenario, burnout=80.0, window="sometimes")


def test_estimate_is_accurate_and_evaluate_reports_it(paper, cli_estimate_dir):
    cameras, tracks, _ = cli_inputs(cli_estimate_dir)
    # burnout=None: found in the tracks, as irtrack detect finds it.
    est = irtrack.estimate(tracks, paper)
    assert est.usable
    impact = est.impact
    assert impact["valid"] and impact["ellipse"]["a_m"] >= impact["ellipse"]["b_m"] > 0
    report = irtrack.evaluate(est)
    assert report["usable"] and report["method"] == "subpixel"
    error_m = 1e3 * report["impact_error_km"]
    # Within 4 sigma of the ellipse's major axis and < 1 km for 0.05 px noise.
    assert error_m < 4 * impact["ellipse"]["a_m"] + 1.0
    assert error_m < 1000.0
    assert report["predicted_impact"]["lat_deg"] == pytest.approx(impact["lat_deg"], abs=1e-7)  # report.yaml: 9 digits
    assert 0 < report["crlb"]["cep50_km"] < 10 * report["cep50_km"]
    assert report["nees"] >= 0


def test_boost_model_runs(paper, cli_estimate_dir):
    cameras, tracks, burnouts = cli_inputs(cli_estimate_dir)
    run_cli("estimate", str(cli_estimate_dir), "--model", "boost")
    est = irtrack.estimate(tracks, paper, cameras=cameras, burnout=burnouts, model="boost")
    cli = irtrack._irtrack._load_yaml(str(cli_estimate_dir / "estimate_boost.yaml"))
    assert_same_tree(est.to_dict(), cli)
    assert est.model == "boost"
    if est.usable:  # the launch and impact regions beside it
        import json
        geo = json.loads((cli_estimate_dir / "estimate_boost_impact.geojson").read_text())
        events = {f["properties"]["event"] for f in geo["features"]}
        assert events == {"launch", "impact"}


def test_estimate_input_checks(paper):
    bad = np.zeros(3, dtype=irtrack.TRACKS_DTYPE)
    with pytest.raises(ValueError, match=r"tracks\['sat1'\]\[0\]"):
        irtrack.estimate({"sat1": bad}, paper, burnout=80.0)
    no_pose = irtrack.Camera(width_px=64, height_px=64, frame_rate_hz=1, psf_sigma_px=1)
    with pytest.raises(ValueError, match="no pose"):
        irtrack.estimate({}, paper, cameras={"sat1": no_pose}, burnout=80.0)
    with pytest.raises(TypeError, match="burnout"):
        irtrack.estimate({}, paper, burnout="soon")


def test_cli_writes_trajectory_oem_and_geojson_beside_the_estimate(cli_estimate_dir):
    """estimate_trajectory.csv/.oem and estimate_impact.geojson/.kml agree with the fit."""
    import json
    scenario = irtrack.Scenario.load(str(cli_estimate_dir / "scenario.yaml"))
    cameras, tracks, burnouts = cli_inputs(cli_estimate_dir)
    est = irtrack.estimate(tracks, scenario, cameras=cameras, burnout=burnouts)
    traj = np.genfromtxt(cli_estimate_dir / "estimate_trajectory.csv", delimiter=",", names=True,
                         dtype=None, encoding="utf-8")
    assert traj["t_s"][0] == pytest.approx(est.epoch_s, abs=1e-9)
    np.testing.assert_allclose([traj[k][0] for k in ("x_m", "y_m", "z_m")], est.state[:3], rtol=1e-12)
    np.testing.assert_allclose(traj["sigma_x_m"][0], np.sqrt(est.covariance[0, 0]), rtol=1e-6)
    assert traj["t_s"][-1] == pytest.approx(est.impact["t_s"], abs=1e-6)
    assert traj["lat_deg"][-1] == pytest.approx(est.impact["lat_deg"], abs=1e-9)
    assert abs(traj["alt_m"][-1]) < 1.0  # the impact is on the ground
    assert np.all(np.diff(traj["t_s"]) > 0)
    assert traj["utc"][0].startswith("2030-01-01T00:")
    oem = (cli_estimate_dir / "estimate_trajectory.oem").read_text().splitlines()
    assert oem[0] == "CCSDS_OEM_VERS = 2.0" and "REF_FRAME = ITRF" in oem and "TIME_SYSTEM = UTC" in oem
    first = next(line for line in oem if line.startswith("2030-"))
    assert first.split()[0] == traj["utc"][0].rstrip("Z")
    np.testing.assert_allclose([float(v) * 1e3 for v in first.split()[1:4]], est.state[:3], atol=1e-5)
    geo = json.loads((cli_estimate_dir / "estimate_impact.geojson").read_text())
    assert geo["type"] == "FeatureCollection"
    point = [f for f in geo["features"] if f["geometry"]["type"] == "Point"][0]
    assert point["geometry"]["coordinates"][1] == pytest.approx(est.impact["lat_deg"], abs=1e-9)
    assert point["properties"]["semi_major_1sigma_m"] == pytest.approx(est.impact["ellipse"]["a_m"], rel=1e-5)
    rings = [f for f in geo["features"] if f["geometry"]["type"] == "Polygon"]
    assert sorted(f["properties"]["confidence"] for f in rings) == [0.5, 0.9]
    ring = np.array(rings[0]["geometry"]["coordinates"][0])
    assert np.array_equal(ring[0], ring[-1])
    assert (cli_estimate_dir / "estimate_impact.kml").read_text().startswith("<?xml")
