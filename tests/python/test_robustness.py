# SPDX-License-Identifier: MIT
"""Bad input from Python is refused with a clear exception, never a crash or a
hang, and odd but valid input gives the right answer (a review's findings)."""
from __future__ import annotations

import pickle
import shutil
from pathlib import Path

import numpy as np
import pytest

import irtrack
from conftest import PAPER, run_cli


def small_tracks(n=60, camera="sat1"):
    rows = np.zeros(n, dtype=irtrack.TRACKS_DTYPE)
    rows["track_id"] = 1
    rows["frame"] = np.arange(n)
    rows["t_s"] = 90.0 + rows["frame"] / 10.0
    rows["u_px"] = 100.0 + rows["frame"]
    rows["v_px"] = 50.0
    rows["sigma_u_px"] = rows["sigma_v_px"] = 0.05
    rows["flux_e"] = np.where(rows["frame"] < 30, 1e6, 1e4)
    rows["snr"] = 50.0
    return rows


def test_none_and_wrong_objects_are_type_errors(paper):
    with pytest.raises(TypeError):
        irtrack.Detector(None)
    with pytest.raises(TypeError):
        irtrack.detect(np.zeros((64, 64), np.uint16), None)
    with pytest.raises(TypeError):
        irtrack.estimate({}, None, burnout=100.0)
    with pytest.raises(TypeError, match=r"cameras\['sat1'\] must be an irtrack.Camera"):
        irtrack.estimate({}, paper, cameras={"sat1": None}, burnout=100.0)
    with pytest.raises(TypeError, match="mapping"):
        irtrack.estimate(small_tracks(), paper, burnout=100.0)
    with pytest.raises(TypeError, match="mapping"):
        irtrack.estimate({"sat1": small_tracks()}, paper, cameras=[paper.cameras["sat1"]], burnout=100.0)
    with pytest.raises(TypeError, match="window must be a str"):
        irtrack.estimate({"sat1": small_tracks()}, paper, burnout=93.0, window=5)
    with pytest.raises(TypeError, match="path"):
        irtrack.read_frame(None)


def test_bad_burnouts_are_refused_not_spun_on(paper):
    tracks = {"sat1": small_tracks()}
    for bad in (float("nan"), float("inf"), {"t_s": float("nan")}, {"t_s": 93.0, "sigma_s": float("nan")}):
        with pytest.raises(ValueError):
            irtrack.estimate(tracks, paper, burnout=bad)
    with pytest.raises(ValueError, match="outside the tracks"):
        irtrack.estimate(tracks, paper, burnout=1e8, model="boost")
    with pytest.raises(ValueError, match="found: False"):
        irtrack.estimate(tracks, paper, burnout={"found": False, "t_s": 0.0, "sigma_s": 0.0})
    with pytest.raises(TypeError, match="numbers"):
        irtrack.estimate(tracks, paper, burnout={"t_s": "soon"})


def test_runaway_requests_are_refused(paper):
    with pytest.raises(ValueError, match="rate_hz"):
        irtrack.simulate(paper, rate_hz=1e7)
    d = paper.to_dict()
    d["scenario"]["self"] = d
    with pytest.raises(ValueError, match="nested deeper"):
        irtrack.Scenario.from_dict(d)


def test_messages_quoting_binary_files_are_kept(tmp_path):
    bad = tmp_path / "burnout.yaml"
    bad.write_bytes(b"schema_version: 1\ncamera_id: a\nfound: \xff\xfe\n")
    with pytest.raises(irtrack.Error) as info:
        irtrack.read_burnout(bad)  # a pathlib.Path is a path too
    assert "burnout.yaml" in str(info.value)


def test_tracker_refuses_frames_out_of_order_and_bad_times():
    tracker = irtrack.Tracker()
    rows = np.zeros(0, dtype=irtrack.DETECTIONS_DTYPE)
    tracker.add_frame(5, 0.5, rows)
    with pytest.raises(ValueError, match="increasing order"):
        tracker.add_frame(5, 0.6, rows)
    with pytest.raises(ValueError, match="finite"):
        tracker.add_frame(6, float("nan"), rows)


def test_track_rows_in_any_order_give_the_same_burnout():
    rows = small_tracks(400)
    rows["t_s"] = rows["frame"] / 10.0
    rows["flux_e"] = np.where(rows["frame"] < 250, 1e6, 1e4)
    sorted_burnout = irtrack.find_burnout(rows)
    shuffled = rows[np.random.default_rng(3).permutation(len(rows))]
    assert irtrack.find_burnout(shuffled) == sorted_burnout
    assert sorted_burnout["found"] and sorted_burnout["sigma_s"] >= 0
    huge = rows.copy()
    huge["track_id"][0] = 2 ** 32 + 1
    with pytest.raises(ValueError, match="track_id"):
        irtrack.find_burnout(huge)
    twice = np.concatenate([rows[:5], rows[:1]])
    with pytest.raises(ValueError, match="twice"):
        irtrack.find_burnout(twice)


def test_camera_values_given_are_checked():
    for key in ("gain_e_per_dn", "read_noise_e", "integration_time_s"):
        with pytest.raises(irtrack.ScenarioError, match=key):
            irtrack.Camera(width_px=64, height_px=64, frame_rate_hz=1.0, psf_sigma_px=1.0, **{key: float("nan")})
        with pytest.raises(irtrack.ScenarioError, match=key):
            irtrack.Camera(width_px=64, height_px=64, frame_rate_hz=1.0, psf_sigma_px=1.0, **{key: -1.0})


def test_encode_png_takes_any_native_uint16_frame(paper, cli_dataset):
    frame, _ = irtrack.render_frame(paper, "sat1", 550)
    again = pickle.loads(pickle.dumps(frame))  # a frame from a multiprocessing worker
    assert irtrack.encode_png(again) == irtrack.encode_png(frame)
    assert irtrack.encode_png(frame[:16, :20].copy())[:8] == b"\x89PNG\r\n\x1a\n"  # smaller than the detector's 32 px
    with pytest.raises(TypeError):
        irtrack.encode_png(frame.astype(">u2"))


def test_hdf5_rewritten_in_the_same_process_is_read_again(tmp_path):
    out = tmp_path / "ds"
    run_cli("render", str(PAPER), "--out", str(out), "--frames", "500:503", "--format", "hdf5", "--quiet")
    first = [f["index"] for f in irtrack.list_frames(out / "sat1" / "frames.h5")]
    assert first == [500, 501, 502]
    shutil.rmtree(out)
    run_cli("render", str(PAPER), "--out", str(out), "--frames", "700:702", "--format", "hdf5", "--quiet")
    items = irtrack.list_frames(out / "sat1" / "frames.h5")
    assert [f["index"] for f in items] == [700, 701]
    frame, t_s = irtrack.read_frame(items[0])
    assert t_s == pytest.approx(70.0)
    with pytest.raises(ValueError, match="slot"):
        irtrack.read_frame(out / "sat1" / "frames.h5")


def test_dataset_pickles_and_checks_its_arguments(cli_dataset, tmp_path):
    ds = irtrack.Dataset(cli_dataset, cameras=["sat2"], format="png")
    copy = pickle.loads(pickle.dumps(ds))
    assert len(copy) == len(ds)
    np.testing.assert_array_equal(copy[0][0], ds[0][0])
    with pytest.raises(TypeError, match="list of camera ids"):
        irtrack.Dataset(cli_dataset, cameras="sat1")
    with pytest.raises(TypeError):
        ds[1.7]
    # A cameras.yaml without poses (frames from elsewhere) still reads.
    bare = tmp_path / "bare"
    (bare / "lab" / "frames").mkdir(parents=True)
    shutil.copy(cli_dataset / "sat1" / "frames" / "000300.png", bare / "lab" / "frames" / "000300.png")
    (bare / "cameras.yaml").write_text("schema_version: 1\ncameras:\n  - {id: lab, width_px: 1280, height_px: 960, "
                                       "frame_rate_hz: 10, first_frame_s: 0}\n")
    lab = irtrack.Dataset(bare)
    assert len(lab) == 1 and not lab.cameras["lab"].has_pose
    assert lab[0][1]["frame"] == 300


def test_a_png_that_claims_a_huge_frame_is_refused_before_decoding(tmp_path):
    import struct
    import zlib
    ihdr = struct.pack(">IIBBBBB", 100000, 100000, 16, 0, 0, 0, 0)
    png = b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + b"IHDR" + ihdr + struct.pack(">I", zlib.crc32(b"IHDR" + ihdr))
    path = tmp_path / "000001.png"
    path.write_bytes(png)
    with pytest.raises(irtrack.InputError, match="outside the readers' limits"):
        irtrack.read_frame(path)
