# SPDX-License-Identifier: MIT
"""irtrack.Dataset over a CLI-rendered dataset (PNG and HDF5) and the readers."""
from __future__ import annotations

import numpy as np
import pytest

import irtrack
from conftest import FRAME_INDICES


def test_dataset_is_a_map_dataset(paper, cli_dataset):
    ds = irtrack.Dataset(cli_dataset, format="png")
    assert len(ds) == 2 * len(FRAME_INDICES)
    assert ds.camera_ids == ["sat1", "sat2"]
    frame, label = ds[0]
    assert label["camera"] == "sat1" and label["frame"] == FRAME_INDICES[0]
    np.testing.assert_array_equal(frame, irtrack.render_frame(paper, "sat1", FRAME_INDICES[0])[0])
    assert {"t_s", "u_px", "v_px", "centroid_u_px", "signal_e", "visible", "phase"} <= set(label)
    assert label["phase"] == "boost"
    last_frame, last = ds[-1]
    assert last["camera"] == "sat2" and last["frame"] == FRAME_INDICES[-1]
    with pytest.raises(IndexError):
        ds[len(ds)]
    labels = [lab for _, lab in ds]
    assert [lab["frame"] for lab in labels] == FRAME_INDICES * 2
    assert ds.scenario().yaml == paper.yaml
    assert ds.burnout("sat1")["found"] in (True, False)
    assert ds.tracks("sat1").dtype == irtrack.TRACKS_DTYPE


def test_hdf5_frames_equal_png_frames(cli_dataset):
    png = irtrack.Dataset(cli_dataset, cameras=["sat2"], format="png")
    h5 = irtrack.Dataset(cli_dataset, cameras=["sat2"], format="hdf5")
    assert len(png) == len(h5) == len(FRAME_INDICES)
    for (a, la), (b, lb) in zip(png, h5):
        np.testing.assert_array_equal(a, b)
        assert la["frame"] == lb["frame"]
        assert lb["t_s"] == pytest.approx(la["t_s"], abs=1e-9)  # HDF5 carries /t_s
    with pytest.raises(KeyError, match="sat3"):
        irtrack.Dataset(cli_dataset, cameras=["sat3"])


def test_readers_name_the_bad_file(tmp_path):
    with pytest.raises(irtrack.InputError, match="cameras.yaml"):
        irtrack.Dataset(tmp_path)
    bad = tmp_path / "tracks.csv"
    bad.write_text("track_id,frame\n1,2\n")
    with pytest.raises(irtrack.InputError, match="tracks.csv"):
        irtrack.read_tracks(str(bad))
    broken = tmp_path / "1.png"
    broken.write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    with pytest.raises(irtrack.InputError, match="1.png"):
        irtrack.read_frame(str(broken))
    with pytest.raises(irtrack.Error, match="nothing"):
        irtrack.list_frames(str(tmp_path / "nothing"))


def test_camera_yaml_and_tracks_round_trip(cli_dataset):
    from conftest import SOURCE_DIR
    lab = irtrack.Camera.load_yaml(str(SOURCE_DIR / "tests" / "data" / "detect" / "camera.yaml"))
    assert (lab.id, lab.width_px, lab.height_px, lab.gain_e_per_dn, lab.saturation_dn) == \
        ("lab_camera", 160, 120, 4.0, 15200.0)
    with pytest.raises(irtrack.ScenarioError, match="psf_sigma_px"):
        irtrack.Camera(width_px=64, height_px=64, frame_rate_hz=1.0, psf_sigma_px=0.0)
    detections = irtrack.read_detections(str(cli_dataset / "sat1" / "detections.csv"))
    assert detections.dtype == irtrack.DETECTIONS_DTYPE and len(detections) > 0


def test_detect_says_why_there_is_no_track_and_estimate_why_no_burnout(cli_dataset, tmp_path):
    """Four frames per camera cannot make a track (5 of 8 are needed): both commands say so."""
    from conftest import cli
    import shutil
    import subprocess
    work = tmp_path / "copy"
    shutil.copytree(cli_dataset, work)
    detect = subprocess.run([cli(), "detect", str(work), "--quiet", "--format", "png"], capture_output=True, text=True)
    assert detect.returncode == 0
    assert "but no track: a track needs 5 detections within 8 frames (--confirm-hits" in detect.stderr
    estimate = subprocess.run([cli(), "estimate", str(work)], capture_output=True, text=True)
    assert estimate.returncode != 0
    assert "no camera saw the burn-out (found: false in" in estimate.stderr
    assert "--burnout-s" in estimate.stderr


def test_a_sparse_dataset_is_tracked(tmp_path):
    """render --every 4 (0.4 s between frames): detect links the frames of the sequence, not of the index."""
    from conftest import PAPER, run_cli
    out = tmp_path / "sparse"
    run_cli("render", str(PAPER), "--out", str(out), "--frames", "0:2000", "--every", "4", "--quiet")
    run_cli("detect", str(out), "--quiet")
    for camera in ("sat1", "sat2"):
        tracks = irtrack.read_tracks(str(out / camera / "tracks.csv"))
        assert len(tracks) > 300  # 500 frames, the target in most of them
        assert set(np.diff(np.unique(tracks["frame"]))) >= {4}
        burnout = irtrack.read_burnout(str(out / camera / "burnout.yaml"))
        assert burnout["found"] and abs(burnout["t_s"] - 80.0) < 1.0
