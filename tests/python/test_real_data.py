# SPDX-License-Identifier: MIT
"""Real data end to end: frames from elsewhere (irtrack's own, stripped of every
irtrack file) -> irtrack detect -> irtrack estimate with no scenario, no truth
and no simulated vehicle (docs/formats.md, "Frames from elsewhere")."""
from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

import irtrack
from conftest import SOURCE_DIR, run_cli

SMOKE = SOURCE_DIR / "data" / "scenarios" / "smoke.yaml"


def test_foreign_frames_to_an_impact_point(tmp_path):
    rendered = tmp_path / "rendered"
    run_cli("render", str(SMOKE), "--out", str(rendered), "--quiet", "--threads", "2")
    truth = irtrack.simulate(irtrack.Scenario.load(SMOKE))["events"]["events"]["impact"]
    # What a user with their own frames has: PNG files and the cameras' poses.
    foreign = tmp_path / "foreign"
    cameras = irtrack.read_cameras(rendered / "cameras.yaml")
    lines = ["schema_version: 1", "cameras:"]
    for camera_id, c in cameras.items():
        shutil.copytree(rendered / camera_id / "frames", foreign / camera_id / "frames")
        r = c.cam_from_ecef
        k = c.intrinsics
        lines += [f"  - id: {camera_id}", f"    width_px: {c.width_px}", f"    height_px: {c.height_px}",
                  f"    frame_rate_hz: {c.frame_rate_hz!r}", f"    first_frame_s: {c.first_frame_s!r}",
                  f"    position_ecef_m: [{', '.join(repr(float(x)) for x in c.position_ecef_m)}]",
                  "    cam_from_ecef: [" + ", ".join("[" + ", ".join(repr(float(x)) for x in row) + "]" for row in r) + "]",
                  f"    fx_px: {k['fx_px']!r}", f"    fy_px: {k['fy_px']!r}", f"    cx_px: {k['cx_px']!r}",
                  f"    cy_px: {k['cy_px']!r}",
                  # What the sensor's datasheet says (the detector needs the
                  # PSF, gain and saturation to measure a saturated plume).
                  "    sensor:", f"      psf_sigma_px: {c.psf_sigma_px!r}", f"      gain_e_per_dn: {c.gain_e_per_dn!r}",
                  f"      read_noise_e: {c.read_noise_e!r}", f"      saturation_dn: {c.saturation_dn!r}",
                  f"      integration_time_s: {c.integration_time_s!r}"]
    (foreign / "cameras.yaml").write_text("\n".join(lines) + "\n")
    assert sorted(p.name for p in foreign.iterdir()) == ["cameras.yaml", "sat1", "sat2"]

    run_cli("detect", str(foreign), "--quiet", "--threads", "2")
    # The fit's settings from a file holding only an estimate: section.
    config = tmp_path / "fit.yaml"
    config.write_text("estimate:\n  burnout_margin_s: 6.0\n  drag_model: ballistic_coefficient\n"
                      "  ballistic_coefficient_kgpm2: 12000.0\n  ballistic_coefficient_log_sigma: 0.3\n")
    result = run_cli("estimate", str(foreign), "--config", str(config), "--epoch-utc", "2030-01-01T00:00:00Z")
    assert "has no scenario.yaml" in result.stderr
    est = irtrack._irtrack._load_yaml(str(foreign / "estimate.yaml"))
    assert est["usable"] is True
    lat, lon = est["impact"]["lat_deg"], est["impact"]["lon_deg"]
    # Within a few km of the true impact (the world's own drag is not known to the fit).
    north = math.radians(lat - truth["lat_deg"]) * 6371e3
    east = math.radians(lon - truth["lon_deg"]) * 6371e3 * math.cos(math.radians(lat))
    assert math.hypot(east, north) < 5000.0, (east, north)
    assert (foreign / "estimate_trajectory.oem").exists() and (foreign / "estimate_impact.geojson").exists()
    # With a scenario.yaml, --config is refused (the scenario's estimate: is the fit's).
    with pytest.raises(AssertionError, match="without a scenario.yaml"):
        run_cli("estimate", str(rendered), "--config", str(config))
