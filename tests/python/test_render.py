# SPDX-License-Identifier: MIT
"""irtrack.render: the CLI's counts and PNG bytes, truth, output buffers."""
from __future__ import annotations

import csv
import struct
import zlib

import numpy as np
import pytest

import irtrack
from conftest import FRAME_INDICES


def decode_png16(data: bytes) -> np.ndarray:
    """A 16-bit grey PNG decoded with zlib alone (filters None, Sub, Up)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert (depth, colour) == (16, 0)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = 2 * width
    out = np.zeros((height, stride), dtype=np.uint8)
    prev = np.zeros(stride, dtype=np.uint8)
    for y in range(height):
        line = raw[y * (stride + 1):(y + 1) * (stride + 1)]
        kind, row = line[0], np.frombuffer(line[1:], dtype=np.uint8).copy()
        if kind == 1:  # Sub: each byte plus the byte 2 before (one 16-bit pixel)
            row = row.astype(np.uint16)
            for x in range(2, stride):
                row[x] = (row[x] + row[x - 2]) & 0xFF
            row = row.astype(np.uint8)
        elif kind == 2:
            row = (row.astype(np.uint16) + prev) .astype(np.uint8)
        else:
            assert kind == 0, f"filter {kind}"
        out[y] = row
        prev = row
    return out.view(">u2").astype(np.uint16).reshape(height, width)


def test_render_equals_cli_png_bytes(paper, cli_dataset):
    for camera_id in paper.camera_ids:
        frames = list(irtrack.render(paper, camera=camera_id, frames=FRAME_INDICES))
        assert len(frames) == len(FRAME_INDICES)
        for (frame, truth), k in zip(frames, FRAME_INDICES):
            assert frame.dtype == np.uint16 and frame.shape == (960, 1280)
            assert truth["frame"] == k
            png = (cli_dataset / camera_id / "frames" / f"{k:06d}.png").read_bytes()
            assert irtrack.encode_png(frame) == png


def test_cli_png_decodes_to_the_rendered_counts(paper, cli_dataset):
    k = FRAME_INDICES[0]
    frame, _ = irtrack.render_frame(paper, "sat1", k)
    decoded = decode_png16((cli_dataset / "sat1" / "frames" / f"{k:06d}.png").read_bytes())
    np.testing.assert_array_equal(decoded, frame)
    via_reader, t_s = irtrack.read_frame(str(cli_dataset / "sat1" / "frames" / f"{k:06d}.png"))
    np.testing.assert_array_equal(via_reader, frame)
    assert t_s is None  # a PNG carries no time


def test_render_is_deterministic_and_truth_matches_truth_csv(paper, cli_dataset):
    with open(cli_dataset / "sat2" / "truth.csv") as f:
        rows = {int(r["frame"]): r for r in csv.DictReader(f)}
    for k in FRAME_INDICES:
        a, truth = irtrack.render_frame(paper, "sat2", k)
        b, _ = irtrack.render_frame(paper, "sat2", k)
        np.testing.assert_array_equal(a, b)
        row = rows[k]
        for key in ("t_s", "u_px", "v_px", "signal_e", "background_e", "peak_snr"):
            # truth.csv holds 6-12 significant digits
            assert truth[key] == pytest.approx(float(row[key]), rel=5e-6, abs=1e-9), key
        assert truth["visible"] == (row["visible"] == "1")
        assert truth["phase"] == row["phase"]
    # Frame 300 is in boost (a plume), 1050 in midcourse.
    assert irtrack.render_frame(paper, "sat1", 300)[1]["phase"] == "boost"
    assert irtrack.render_frame(paper, "sat1", 1050)[1]["phase"] == "midcourse"


def test_render_into_a_buffer(paper):
    out = np.zeros((960, 1280), dtype=np.uint16)
    frame, _ = irtrack.render_frame(paper, "sat1", 550, out=out)
    assert frame is out
    np.testing.assert_array_equal(out, irtrack.render_frame(paper, "sat1", 550)[0])
    with pytest.raises(ValueError, match="C-contiguous"):
        irtrack.render_frame(paper, "sat1", 550, out=np.zeros((1280, 960), np.uint16).T)
    with pytest.raises(ValueError, match="shape"):
        irtrack.render_frame(paper, "sat1", 550, out=np.zeros((10, 10), np.uint16))
    with pytest.raises(TypeError, match="uint16"):
        irtrack.render_frame(paper, "sat1", 550, out=np.zeros((960, 1280), np.float32))
    with pytest.raises(ValueError, match=">= 0"):
        irtrack.render_frame(paper, "sat1", -1)
    with pytest.raises(ValueError, match="camera="):
        next(irtrack.render(paper))


def test_scenario_without_render_section_cannot_render(paper):
    d = paper.to_dict()
    del d["render"]
    bare = irtrack.Scenario.from_dict(d)
    assert not bare.has_render
    with pytest.raises(ValueError, match="render"):
        irtrack.render_frame(bare, "sat1", 0)
