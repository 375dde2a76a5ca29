#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Checks the FITS frames of an irtrack dataset against its PNG frames.

usage: check_fits.py DATASET_DIR

For every <camera>/frames/NNNNNN.fits that has a .png beside it: opens the
FITS with astropy, checks the header (BITPIX 16, BZERO 32768, CAMERA, FRAME,
T_S against truth.csv) and that the pixel values equal the PNG's (read with
OpenCV's cv2 when it is installed, else Pillow, else the small PNG reader
below).
When `source-extractor` (SExtractor) is on the PATH, runs it on each frame
with a drawn target and checks that it finds a source within 1.5 px of the
truth centroid (FITS convention: x = u + 1, y = v + 1). Prints
"check_fits: OK" and exits 0 on success.
"""
import csv
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

import numpy as np
from astropy.io import fits


def read_png16(path):
    """A 16-bit greyscale, non-interlaced PNG as a uint16 array."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(path + ": not a PNG")
    pos, idat, header = 8, [], None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        chunk = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", chunk)
        elif kind == b"IDAT":
            idat.append(chunk)
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    if depth != 16 or colour != 0 or interlace != 0:
        raise ValueError(path + ": expected 16-bit grey, non-interlaced")
    raw = np.frombuffer(zlib.decompress(b"".join(idat)), dtype=np.uint8)
    stride, bpp = 2 * width, 2
    raw = raw.reshape(height, stride + 1)
    out = np.zeros((height, stride), dtype=np.int32)
    previous = np.zeros(stride, dtype=np.int32)
    for y in range(height):
        kind, line = raw[y, 0], raw[y, 1:].astype(np.int32)
        if kind == 0:
            row = line
        elif kind == 2:
            row = (line + previous) & 0xFF
        elif kind == 1:  # Sub: a running sum per byte of the sample, modulo 256
            row = np.empty(stride, dtype=np.int32)
            for phase in range(bpp):
                row[phase::bpp] = np.cumsum(line[phase::bpp]) & 0xFF
        else:
            row = np.zeros(stride, dtype=np.int32)
            for x in range(stride):
                a = row[x - bpp] if x >= bpp else 0
                b = previous[x]
                c = previous[x - bpp] if x >= bpp else 0
                if kind == 1:
                    p = a
                elif kind == 3:
                    p = (a + b) // 2
                else:
                    pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                    p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                row[x] = (line[x] + p) & 0xFF
        out[y] = row
        previous = row
    return (out[:, 0::2] * 256 + out[:, 1::2]).astype(np.uint16)


def read_png(path):
    """With OpenCV if installed, else Pillow, else the slow reader above."""
    try:
        import cv2
    except ImportError:
        cv2 = None
    if cv2 is not None:
        image = cv2.imread(path, cv2.IMREAD_UNCHANGED)
        if image is None or image.dtype != np.uint16:
            raise ValueError(path + ": not a 16-bit image")
        return image
    try:
        from PIL import Image
    except ImportError:
        return read_png16(path)
    with Image.open(path) as image:
        if image.mode not in ("I;16", "I;16B", "I"):
            raise ValueError(path + ": not a 16-bit image (mode %s)" % image.mode)
        return np.array(image).astype(np.uint16)


def truth_rows(camera_dir):
    with open(os.path.join(camera_dir, "truth.csv")) as f:
        return {int(row["frame"]): row for row in csv.DictReader(f)}


def sextractor_sources(fits_path, saturate):
    """(x, y) of SExtractor's detections, FITS pixel convention."""
    exe = shutil.which("source-extractor") or shutil.which("sex")
    if exe is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        params = os.path.join(tmp, "params")
        catalog = os.path.join(tmp, "out.cat")
        with open(params, "w") as f:
            f.write("X_IMAGE\nY_IMAGE\nFLUX_AUTO\nFLAGS\n")
        subprocess.run([exe, fits_path, "-CATALOG_NAME", catalog, "-CATALOG_TYPE", "ASCII",
                        "-PARAMETERS_NAME", params, "-FILTER", "N", "-DETECT_THRESH", "5",
                        "-DETECT_MINAREA", "3", "-GAIN_KEY", "GAIN", "-SATUR_LEVEL", str(saturate),
                        "-BACK_SIZE", "64", "-VERBOSE_TYPE", "QUIET"],
                       check=True, cwd=tmp)
        sources = []
        with open(catalog) as f:
            for line in f:
                if line.strip() and not line.startswith("#"):
                    x, y = line.split()[:2]
                    sources.append((float(x), float(y)))
        return sources


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    root = sys.argv[1]
    checked, extracted = 0, 0
    for camera in sorted(os.listdir(root)):
        frames_dir = os.path.join(root, camera, "frames")
        if not os.path.isdir(frames_dir):
            continue
        truth = truth_rows(os.path.join(root, camera))
        for name in sorted(os.listdir(frames_dir)):
            if not name.endswith(".fits"):
                continue
            fits_path = os.path.join(frames_dir, name)
            png_path = fits_path[:-5] + ".png"
            frame = int(name[:-5])
            with fits.open(fits_path) as hdul:
                header = hdul[0].header
                data = hdul[0].data
                assert header["BITPIX"] == 16 and header["BZERO"] == 32768, fits_path
                assert header["CAMERA"] == camera and header["FRAME"] == frame, fits_path
                assert abs(header["T_S"] - float(truth[frame]["t_s"])) < 1e-9, fits_path
                saturate = header["SATURATE"]
                assert data.dtype == np.uint16, (fits_path, data.dtype)
                if os.path.exists(png_path):
                    png = read_png(png_path)
                    assert png.shape == data.shape, (png.shape, data.shape)
                    assert np.array_equal(png, data), fits_path + ": pixels differ from the PNG"
            checked += 1
            row = truth[frame]
            if float(row["signal_e"]) > 0 and row["centroid_u_px"] != "nan":
                sources = sextractor_sources(fits_path, saturate)
                if sources is not None:
                    x = float(row["centroid_u_px"]) + 1.0
                    y = float(row["centroid_v_px"]) + 1.0
                    best = min(((sx - x) ** 2 + (sy - y) ** 2) ** 0.5 for sx, sy in sources) \
                        if sources else float("inf")
                    assert best < 1.5, "%s: SExtractor found no source within 1.5 px of the truth " \
                                       "(%.2f, %.2f); nearest %.2f px" % (fits_path, x, y, best)
                    print("%s: SExtractor source %.3f px from the truth centroid" % (fits_path, best))
                    extracted += 1
    if checked == 0:
        print("check_fits: no FITS frames under " + root)
        return 1
    print("check_fits: OK (%d FITS frames equal their PNG; %d checked with SExtractor)"
          % (checked, extracted))
    return 0


if __name__ == "__main__":
    sys.exit(main())
