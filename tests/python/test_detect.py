# SPDX-License-Identifier: MIT
"""irtrack.detect on the CLI's frames and on frames of one's own; input checks;
the GIL; Tracker and find_burnout."""
from __future__ import annotations

import os
import threading
import time

import numpy as np
import pytest

import irtrack
from conftest import FRAME_INDICES

FLOAT_FIELDS = ("t_s", "u_px", "v_px", "sigma_u_px", "sigma_v_px", "cov_uv_px2", "flux_e", "snr",
                "plume_axis_u_px", "plume_axis_v_px")


def assert_same_detections(a: np.ndarray, b: np.ndarray) -> None:
    """Equal rows; b may come from a CSV with 12 significant digits."""
    assert len(a) == len(b)
    np.testing.assert_array_equal(a["frame"], b["frame"])
    np.testing.assert_array_equal(a["flags"], b["flags"])
    for name in FLOAT_FIELDS:
        np.testing.assert_allclose(a[name], b[name], rtol=1e-10, atol=1e-12, err_msg=name)


def test_detect_equals_cli_detections_csv(paper, cli_dataset):
    for camera_id in paper.camera_ids:
        camera = paper.cameras[camera_id]
        detector = irtrack.Detector(camera)
        cli = irtrack.read_detections(str(cli_dataset / camera_id / "detections.csv"))
        assert len(cli) > 0
        for k in FRAME_INDICES:
            frame, _ = irtrack.render_frame(paper, camera_id, k)
            ours = detector.detect(frame, frame_index=k)
            assert_same_detections(ours, cli[cli["frame"] == k])
            # The one-call form and a frame read back from the CLI's file agree.
            png, _ = irtrack.read_frame(str(cli_dataset / camera_id / "frames" / f"{k:06d}.png"))
            assert_same_detections(irtrack.detect(png, camera, frame_index=k), ours)


def test_frame_checks_raise_clear_errors(paper):
    camera = paper.cameras["sat1"]
    frame, _ = irtrack.render_frame(paper, "sat1", 550)
    with pytest.raises(TypeError, match="dtype"):
        irtrack.detect(frame.astype(np.int32), camera)
    with pytest.raises(TypeError, match="dtype"):
        irtrack.detect(frame.astype(np.float64), camera)
    with pytest.raises(TypeError, match="numpy.ndarray"):
        irtrack.detect(frame.tolist(), camera)
    with pytest.raises(ValueError, match="2-D"):
        irtrack.detect(frame[None], camera)
    with pytest.raises(ValueError, match="32 to 32768"):
        irtrack.detect(frame[:8, :8], camera)
    with pytest.raises(ValueError, match="camera sat1 is 1280 x 960"):
        irtrack.detect(frame[:500, :600], camera)
    bad = frame.astype(np.float32)
    bad[3, 4] = np.nan
    with pytest.raises(ValueError, match=r"frame\[3, 4\]"):
        irtrack.detect(bad, camera)
    with pytest.raises(TypeError, match="big-endian"):
        irtrack.detect(frame.astype(">u2"), camera)


def test_any_layout_and_float32_give_the_same_detections(paper):
    camera = paper.cameras["sat1"]
    frame, _ = irtrack.render_frame(paper, "sat1", 1050)
    reference = irtrack.detect(frame, camera, frame_index=1050)
    assert len(reference) >= 1
    assert_same_detections(irtrack.detect(np.asfortranarray(frame), camera, frame_index=1050), reference)
    assert_same_detections(irtrack.detect(frame.astype(np.float32), camera, frame_index=1050), reference)
    # A row-strided view (every other column of a wider buffer).
    wide = np.zeros((960, 2560), dtype=np.uint16)
    wide[:, ::2] = frame
    assert_same_detections(irtrack.detect(wide[:, ::2], camera, frame_index=1050), reference)


def test_options_are_checked(paper):
    camera = paper.cameras["sat1"]
    with pytest.raises(TypeError, match="did you mean 'threshold_snr'"):
        irtrack.Detector(camera, threshold_snrr=5.0)
    with pytest.raises(TypeError, match="did you mean 'min_snr'"):
        irtrack.detect(np.zeros((960, 1280), np.uint16), camera, options={"min_snrr": 6.0})
    with pytest.raises(irtrack.ScenarioError, match="min_snr"):
        irtrack.Detector(camera, min_snr=-1.0)
    with pytest.raises(TypeError, match="wrong type"):
        irtrack.Detector(camera, max_sources_per_frame="many")
    with pytest.raises(TypeError, match="did you mean 'confirm_hits'"):
        irtrack.Tracker(confirm_hit=3)


def gaussian_frame(rng, u: float, v: float, flux: float, sigma: float = 1.0, shape=(128, 160)) -> np.ndarray:
    """A point source of `flux` e- at (u, v) (pixel centres at integers) on 200 e- of sky, gain 1."""
    y, x = np.mgrid[0:shape[0], 0:shape[1]]
    source = flux / (2 * np.pi * sigma ** 2) * np.exp(-((x - u) ** 2 + (y - v) ** 2) / (2 * sigma ** 2))
    return rng.poisson(200.0 + source).astype(np.uint16)


def test_detect_a_frame_of_ones_own():
    rng = np.random.default_rng(1)
    camera = irtrack.Camera(width_px=160, height_px=128, frame_rate_hz=10.0, psf_sigma_px=1.0,
                            gain_e_per_dn=1.0, id="lab")
    assert not camera.has_pose and camera.position_ecef_m is None
    errors, others = [], 0
    for i in range(20):
        u, v = 60.0 + rng.uniform(-0.5, 0.5), 70.0 + rng.uniform(-0.5, 0.5)
        dets = irtrack.detect(gaussian_frame(rng, u, v, 5000.0), camera, frame_index=i)
        near = np.hypot(dets["u_px"] - u, dets["v_px"] - v) < 1.0
        assert near.sum() == 1  # the source, found once
        others += int((~near).sum())  # noise peaks at the threshold, ~5 sigma
        d = dets[near][0]
        assert d["t_s"] == pytest.approx(i / 10.0)
        assert d["snr"] == pytest.approx(5000.0 / np.sqrt(5000.0 + 4 * np.pi * 200.0), rel=0.15)
        errors.append((d["u_px"] - u, d["v_px"] - v, d["sigma_u_px"]))
    assert others <= 2
    errors = np.array(errors)
    # Unbiased and as precise as it says: chi2 of 40 values near 40.
    assert np.abs(errors[:, :2].mean(axis=0)).max() < 0.03
    chi2 = ((errors[:, :2] / errors[:, 2:3]) ** 2).sum()
    assert 15 < chi2 < 75


def test_gil_is_released_while_detecting(paper):
    if (os.cpu_count() or 1) < 2:
        pytest.skip("needs 2 cores")
    camera = paper.cameras["sat1"]
    frames = [irtrack.render_frame(paper, "sat1", k)[0] for k in (1000, 1010, 1020, 1030)]
    detectors = [irtrack.Detector(camera), irtrack.Detector(camera)]
    repeats = 6

    def work(detector):
        for _ in range(repeats):
            for f in frames:
                detector.detect(f)

    work(detectors[0])  # warm up the scratch buffers
    work(detectors[1])
    best_ratio = np.inf
    for _ in range(5):  # the best of five: another job may share the cores
        t0 = time.perf_counter()
        work(detectors[0])
        work(detectors[1])
        serial = time.perf_counter() - t0
        threads = [threading.Thread(target=work, args=(d,)) for d in detectors]
        t0 = time.perf_counter()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        parallel = time.perf_counter() - t0
        best_ratio = min(best_ratio, parallel / serial)
    assert best_ratio < 0.7, f"two threads took {best_ratio:.2f} of the serial time"


def test_a_detector_is_not_shared_between_threads(paper):
    camera = paper.cameras["sat1"]
    frame, _ = irtrack.render_frame(paper, "sat1", 550)
    detector = irtrack.Detector(camera)
    errors = []

    def work():
        try:
            for _ in range(20):
                detector.detect(frame)
        except ValueError as e:
            errors.append(str(e))

    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    # Either they never overlapped, or the overlap was refused, never a crash.
    assert all("one Detector per thread" in e for e in errors)


def synthetic_track_detections(n: int, burnout_frame: int):
    rows = np.zeros(n, dtype=irtrack.DETECTIONS_DTYPE)
    rows["frame"] = np.arange(n)
    rows["t_s"] = rows["frame"] / 10.0
    rows["u_px"] = 100.0 + 2.0 * rows["t_s"]
    rows["v_px"] = 50.0 + 1.0 * rows["t_s"]
    rows["sigma_u_px"] = rows["sigma_v_px"] = 0.05
    rows["flux_e"] = np.where(rows["frame"] < burnout_frame, 1e6, 1e4)
    rows["snr"] = np.where(rows["frame"] < burnout_frame, 500.0, 50.0)
    return rows


def test_tracker_links_and_burnout_is_found():
    rows = synthetic_track_detections(400, burnout_frame=250)
    tracker = irtrack.Tracker("cam")
    for row in rows:
        tracker.add_frame(int(row["frame"]), float(row["t_s"]), rows[rows["frame"] == row["frame"]])
    tracks = tracker.tracks()
    assert set(tracks["track_id"]) == {int(tracks["track_id"][0])}
    assert len(tracks) == 400
    np.testing.assert_allclose(tracks["u_px"], rows["u_px"])
    burnout = irtrack.find_burnout(tracks)
    assert burnout["found"] and burnout["method"] in ("log_flux_step", "subframe_flux")
    # The drop is between frames 249 and 250 (t = 24.9 .. 25.0 s).
    assert 24.8 < burnout["t_s"] < 25.1
    with pytest.raises(irtrack.ScenarioError):
        irtrack.find_burnout(tracks, min_drop_log10=-1.0)


def test_detections_array_checks():
    tracker = irtrack.Tracker()
    with pytest.raises(ValueError, match="structured"):
        tracker.add_frame(0, 0.0, np.zeros(3))
    rows = synthetic_track_detections(2, 1)
    rows["sigma_u_px"][1] = 0.0
    with pytest.raises(ValueError, match=r"detections\[1\]"):
        tracker.add_frame(0, 0.0, rows)
