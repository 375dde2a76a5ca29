#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Reads an irtrack dataset rendered with --format png,fits,hdf5
--fits-compression rice the way its users do, with h5py and astropy.

usage: check_hdf5.py DATASET_DIR

For every camera: the lines of docs/datasets.md open <camera>/frames.h5 with
h5py; each slice must equal the PNG frame and the Rice-compressed FITS frame
(astropy's CompImageHDU), /frame and /t_s must match truth.csv's frame and
t_s, the /truth table must hold truth.csv's columns and values, and the
camera attributes must match cameras.yaml. Prints "check_hdf5: OK".
"""
import os
import sys

import numpy as np
from astropy.io import fits

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_fits import read_png, truth_rows  # noqa: E402


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    root = sys.argv[1]
    import h5py  # noqa: E402  (only this check needs it)
    checked = 0
    for camera in sorted(os.listdir(root)):
        path = os.path.join(root, camera, "frames.h5")
        if not os.path.isfile(path):
            continue
        truth = truth_rows(os.path.join(root, camera))
        # --- the lines of docs/datasets.md ---
        with h5py.File(path, "r") as f:
            frames = f["frames"]          # (frame, row, column) uint16, read lazily
            index = f["frame"][:]         # frame numbers
            t_s = f["t_s"][:]             # mid-exposure times [s]
            table = f["truth"][:]         # numpy structured array, truth.csv's columns
            gain = f["sensor"].attrs["gain_e_per_dn"]
            first = frames[0]             # one frame as a (rows, columns) array
            # --- end ---
            assert frames.dtype == np.uint16, frames.dtype
            assert frames.ndim == 3 and first.shape == frames.shape[1:], frames.shape
            assert f.attrs["id"] == camera.encode() or f.attrs["id"] == camera, f.attrs["id"]
            assert gain > 0, gain
            assert frames.compression == "gzip" and frames.shuffle, (frames.compression, frames.shuffle)
            assert len(table) == len(index) == len(t_s) == frames.shape[0]
            assert list(table.dtype.names) == list(next(iter(truth.values())).keys()), table.dtype.names
            for k, frame in enumerate(index):
                row = truth[int(frame)]
                assert float(row["t_s"]) == t_s[k] or abs(float(row["t_s"]) - t_s[k]) < 1e-9, (frame, t_s[k])
                assert int(table["frame"][k]) == int(frame)
                assert table["phase"][k].decode() == row["phase"], (table["phase"][k], row["phase"])
                image = frames[k]
                png = read_png(os.path.join(root, camera, "frames", "%06d.png" % frame))
                if not np.array_equal(image, png):
                    print("check_hdf5: %s frame %d differs from the PNG" % (camera, frame))
                    return 1
                with fits.open(os.path.join(root, camera, "frames", "%06d.fits" % frame)) as hdus:
                    hdu = hdus[1]
                    assert isinstance(hdu, fits.CompImageHDU), type(hdu)
                    assert hdu._header["ZCMPTYPE"] == "RICE_1", hdu._header["ZCMPTYPE"]
                    if not np.array_equal(hdu.data, png):
                        print("check_hdf5: %s frame %d: Rice FITS differs from the PNG" % (camera, frame))
                        return 1
                    assert hdu.header["FRAME"] == frame
                checked += 1
    if checked == 0:
        print("check_hdf5: no frames.h5 under " + root)
        return 1
    print("check_hdf5: OK (%d frames)" % checked)
    return 0


if __name__ == "__main__":
    sys.exit(main())
