#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Render + detect of one frame through Python against the same loop in C++.

    PYTHONPATH=build/python python3 bench/python_bench.py [SCENARIO] [--frames N] [--repeats R]

Both loops render and detect the same midcourse frames of one camera on one
thread, with a reused detector; the C++ loop also reuses its frame buffer,
the Python one gets a new NumPy array per frame (what irtrack.render gives).
Runs are interleaved and the best of R kept, so both see the same machine.
Prints ms per frame of each and the Python overhead in %.
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time

import irtrack


def main() -> int:
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?",
                        default=os.path.normpath(os.path.join(here, "..", "data", "scenarios", "paper.yaml")))
    parser.add_argument("--camera", default="sat1")
    parser.add_argument("--first", type=int, default=1000, help="first frame (default 1000: midcourse)")
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    scn = irtrack.Scenario.load(args.scenario)
    camera = scn.cameras[args.camera]
    frames = list(range(args.first, args.first + args.frames))
    detector = irtrack.Detector(camera)
    irtrack._irtrack._render_detect_seconds(scn, args.camera, frames[:5])  # warm-up

    def python_loop() -> tuple[float, int]:
        n = 0
        t0 = time.perf_counter()
        for frame, truth in irtrack.render(scn, camera=args.camera, frames=frames):
            n += len(detector.detect(frame, frame_index=truth["frame"]))
        return time.perf_counter() - t0, n

    python_loop()
    best_py, best_cpp = float("inf"), float("inf")
    for _ in range(args.repeats):
        cpp_s, n_cpp = irtrack._irtrack._render_detect_seconds(scn, args.camera, frames)
        py_s, n_py = python_loop()
        best_cpp, best_py = min(best_cpp, cpp_s), min(best_py, py_s)
        if n_cpp != n_py:
            print(f"python_bench: the loops found {n_py} and {n_cpp} detections", file=sys.stderr)
            return 1
    per_cpp = 1e3 * best_cpp / len(frames)
    per_py = 1e3 * best_py / len(frames)
    print(f"python_bench: {platform.node()} {os.cpu_count()} cpu, {time.strftime('%Y-%m-%d')}, "
          f"{scn.source} camera {args.camera}, frames {frames[0]}..{frames[-1]}, best of {args.repeats}")
    print(f"  C++    render + detect: {per_cpp:8.3f} ms/frame")
    print(f"  Python render + detect: {per_py:8.3f} ms/frame")
    print(f"  overhead: {100.0 * (per_py / per_cpp - 1.0):+.1f} %  (goal: within 10 %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
