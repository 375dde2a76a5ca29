# SPDX-License-Identifier: MIT
"""Fixtures of the Python package's tests: the CLI's own outputs for the same
scenario, made once per session in a temporary directory, so every test
compares irtrack (Python) with irtrack (CLI).

CTest sets IRTRACK_CLI (the irtrack binary), IRTRACK_SOURCE_DIR and
PYTHONPATH (build/python)."""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import irtrack

SOURCE_DIR = Path(os.environ.get("IRTRACK_SOURCE_DIR", Path(__file__).resolve().parents[2]))
PAPER = SOURCE_DIR / "data" / "scenarios" / "paper.yaml"
# Boost (plume) and midcourse frames of paper.yaml (10 Hz, burn-out at 80 s).
FRAMES = "300:1300"
EVERY = "250"
FRAME_INDICES = [300, 550, 800, 1050]


def cli() -> str:
    path = os.environ.get("IRTRACK_CLI")
    if not path:
        pytest.skip("IRTRACK_CLI is not set (run through ctest)")
    return path


def run_cli(*args: str) -> subprocess.CompletedProcess:
    result = subprocess.run([cli(), *args], capture_output=True, text=True)
    if result.returncode != 0:
        raise AssertionError(f"irtrack {' '.join(args)} failed ({result.returncode}):\n{result.stderr}")
    return result


@pytest.fixture(scope="session")
def paper() -> irtrack.Scenario:
    return irtrack.Scenario.load(str(PAPER))


@pytest.fixture(scope="session")
def cli_dataset(tmp_path_factory) -> Path:
    """`irtrack render paper.yaml` (four frames per camera, PNG, FITS and HDF5), then `irtrack detect`."""
    out = tmp_path_factory.mktemp("cli") / "paper"
    run_cli("render", str(PAPER), "--out", str(out), "--frames", FRAMES, "--every", EVERY,
            "--format", "png,fits,hdf5", "--quiet", "--threads", "2")
    run_cli("detect", str(out), "--format", "png", "--quiet", "--threads", "2")
    return out


def write_tracks_csv(path: Path, tracks: np.ndarray) -> None:
    """tracks.csv as irtrack detect writes it (its columns, 17 digits)."""
    names = tracks.dtype.names
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for row in tracks:
            f.write(",".join(repr(float(row[n])) if row.dtype[n].kind == "f" else str(int(row[n]))
                             for n in names) + "\n")


@pytest.fixture(scope="session")
def cli_estimate_dir(tmp_path_factory, paper) -> Path:
    """`irtrack simulate paper.yaml`, tracks.csv of its truth tracks with
    noise (seeded), a burnout.yaml per camera, then `irtrack estimate`."""
    out = tmp_path_factory.mktemp("est") / "paper"
    run_cli("simulate", str(PAPER), "--out", str(out))
    truth = irtrack.simulate(paper)
    burnout_s = truth["events"]["events"]["burnout"]["t_s"]
    rng = np.random.default_rng(20261224)
    for camera_id, track in truth["tracks"].items():
        seen = track[track["visible"]]
        n = len(seen)
        rows = np.zeros(n, dtype=irtrack.TRACKS_DTYPE)
        rows["track_id"] = 1
        rows["frame"] = seen["frame"]
        rows["t_s"] = seen["t_s"]
        rows["u_px"] = seen["u_px"] + rng.normal(0.0, 0.05, n)
        rows["v_px"] = seen["v_px"] + rng.normal(0.0, 0.05, n)
        rows["sigma_u_px"] = 0.05
        rows["sigma_v_px"] = 0.05
        rows["cov_uv_px2"] = 0.0
        rows["flux_e"] = np.where(seen["t_s"] < burnout_s, 1e6, 1e4)
        rows["snr"] = np.where(seen["t_s"] < burnout_s, 300.0, 30.0)
        write_tracks_csv(out / camera_id / "tracks.csv", rows)
        (out / camera_id / "burnout.yaml").write_text(
            f"schema_version: 1\ncamera_id: {camera_id}\nfound: true\nmethod: log_flux_step\n"
            f"t_s: {burnout_s + 0.05!r}\nsigma_s: 0.05\nlast_bright_frame: -1\nfirst_dim_frame: -1\n")
    run_cli("estimate", str(out))
    return out

