#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Quick start: render 100 frames of the paper's scenario, detect the target in
each, score the detections against the truth, and plot them when matplotlib
is installed.

    PYTHONPATH=build/python python3 examples/quickstart.py [--plot quickstart.png]
"""
from __future__ import annotations

import argparse
import os

import numpy as np

import irtrack

here = os.path.dirname(os.path.abspath(__file__))
parser = argparse.ArgumentParser(description="render, detect and score 100 frames")
parser.add_argument("--scenario", default=os.path.join(here, "..", "data", "scenarios", "paper.yaml"))
parser.add_argument("--camera", default="sat1")
parser.add_argument("--plot", default="", help="write a plot of the errors to this PNG (needs matplotlib)")
args = parser.parse_args()

scn = irtrack.Scenario.load(args.scenario)
camera = scn.cameras[args.camera]
detector = irtrack.Detector(camera)  # reused: its scratch buffers stay allocated

errors, snrs = [], []
for frame, truth in irtrack.render(scn, camera=args.camera, frames=range(1000, 1100)):
    dets = detector.detect(frame, frame_index=truth["frame"])
    if not truth["visible"] or len(dets) == 0:
        continue
    # The detection nearest the true centroid of the rendered blob.
    d = np.hypot(dets["u_px"] - truth["centroid_u_px"], dets["v_px"] - truth["centroid_v_px"])
    best = dets[np.argmin(d)]
    errors.append((best["u_px"] - truth["centroid_u_px"], best["v_px"] - truth["centroid_v_px"],
                   best["sigma_u_px"], best["sigma_v_px"]))
    snrs.append(best["snr"])

e = np.array(errors)
print(f"{len(e)} frames with the target detected, median SNR {np.median(snrs):.1f}")
print(f"centroid error rms: u {np.sqrt(np.mean(e[:, 0] ** 2)):.4f} px, v {np.sqrt(np.mean(e[:, 1] ** 2)):.4f} px")
print(f"the detector's own 1-sigma (median): u {np.median(e[:, 2]):.4f} px, v {np.median(e[:, 3]):.4f} px")
print(f"normalised error rms (1 when the sigmas are honest): "
      f"u {np.sqrt(np.mean((e[:, 0] / e[:, 2]) ** 2)):.2f}, v {np.sqrt(np.mean((e[:, 1] / e[:, 3]) ** 2)):.2f}")

if args.plot:
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed (apt-get install python3-matplotlib): no plot")
    else:
        fig, ax = plt.subplots(figsize=(5, 5))
        ax.scatter(e[:, 0], e[:, 1], s=8)
        ax.set_xlabel("u error [px]")
        ax.set_ylabel("v error [px]")
        ax.set_title(f"{scn.source}: {args.camera}, frames 1000-1099")
        ax.set_aspect("equal")
        fig.savefig(args.plot, dpi=120, bbox_inches="tight")
        print(f"wrote {args.plot}")
