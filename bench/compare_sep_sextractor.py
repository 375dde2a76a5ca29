#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Centroid accuracy and speed of irtrack's detector against SEP and
SExtractor (issue 4), on the same synthetic 1280x960 FITS frames.

The frames (smooth clutter, shot and read noise, point sources at random
subpixel positions with a known Cramer-Rao bound) and irtrack's detections
come from the helper binary bench/detect_fits_helper (build target
detect_fits_helper). SEP (python3-sep) gives its windowed centroid
(sep.winpos, the XWIN of SExtractor) on its own detections and, as "SEP
forced", started at every true source's nearest pixel (the centroid
estimator alone, free of detection losses and of the selection of noise-
brightened sources); SExtractor (source-extractor) gives its XWIN_IMAGE.
Both use a 64 px background mesh like irtrack. A detection is
matched to the nearest true source within 2 px. Printed per PSF sigma and
SNR: matched sources, bias and per-axis RMS [px], the root-mean-square
Cramer-Rao bound [px], RMS / CRLB and the median CPU ms per frame (irtrack:
the per-frame step on one thread, file reading excluded; SEP: background +
extraction + winpos on the loaded array, SEP is single-threaded; SExtractor:
wall time of the
whole process per frame, including its start-up and FITS reading, so only
indicative). Both are given the PSF-matched filter and a 5-sigma (SEP) or
3-sigma per-pixel (SExtractor) threshold; their false detections are counted
but only matched sources enter the accuracy figures.

Usage: bench/compare_sep_sextractor.py HELPER [--frames N] [--sigmas 0.5,1,1.5]
       [--snrs 10,20,50] [--work DIR] [--no-sextractor]
       bench/compare_sep_sextractor.py HELPER --dataset DIR [--camera sat1] [--every K]
         speed only, on the FITS frames of a dataset written by
         `irtrack render --format fits|both` (the reference frames): the
         median and mean CPU ms per frame of irtrack's per-frame step and of
         SEP (background + extraction + winpos) on the same frames, and
         their ratio.
Debian packages: python3-sep python3-astropy source-extractor.
"""
import argparse
import csv
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

try:
    import sep
    from astropy.io import fits
except ImportError as e:  # pragma: no cover
    sys.exit(f"compare_sep_sextractor: {e}; apt-get install python3-sep python3-astropy "
             "(and run with /usr/bin/python3)")

MATCH_GATE_PX = 2.0
BACK_CELL_PX = 64


def read_truth(work):
    truth = {}
    with open(os.path.join(work, "truth.csv")) as f:
        for row in csv.DictReader(f):
            truth.setdefault(row["file"], []).append(
                (float(row["u_px"]), float(row["v_px"]), float(row["crlb_u_px"]),
                 float(row["crlb_v_px"])))
    with open(os.path.join(work, "sensor.csv")) as f:
        sensor = next(csv.DictReader(f))
    return truth, {k: float(v) for k, v in sensor.items()}


def score(truth, detections):
    """detections: {file: [(u, v), ...]} -> dict of figures."""
    eu, ev, crlb2 = [], [], []
    missed = 0
    false = 0
    for name, sources in truth.items():
        dets = list(detections.get(name, []))
        used = set()
        for (u, v, cu, cv) in sources:
            best, best_d = None, MATCH_GATE_PX
            for i, (du, dv) in enumerate(dets):
                d = math.hypot(du - u, dv - v)
                if d <= best_d and i not in used:
                    best, best_d = i, d
            if best is None:
                missed += 1
                continue
            used.add(best)
            eu.append(dets[best][0] - u)
            ev.append(dets[best][1] - v)
            crlb2.append(0.5 * (cu * cu + cv * cv))
        false += len(dets) - len(used)
    if not eu:
        return dict(n=0, missed=missed, false=false)
    eu, ev = np.array(eu), np.array(ev)
    rms = math.sqrt(0.5 * (np.mean(eu ** 2) + np.mean(ev ** 2)))
    crlb = math.sqrt(np.mean(crlb2))
    return dict(n=len(eu), missed=missed, false=false, bias_u=eu.mean(), bias_v=ev.mean(),
                rms=rms, crlb=crlb, ratio=rms / crlb)


def run_irtrack(helper, work, files, sensor):
    out = subprocess.run([helper, "detect", "--sigma", str(sensor["psf_sigma_px"]), "--gain",
                          str(sensor["gain_e_per_dn"]), "--saturation",
                          str(sensor["saturation_dn"])] + files,
                         check=True, capture_output=True, text=True).stdout
    dets, ms = {}, float("nan")
    for line in out.splitlines():
        if line.startswith("# ms_per_frame"):
            ms = float(line.split()[-1])
        elif line and not line.startswith("file,"):
            p = line.split(",")
            dets.setdefault(p[0], []).append((float(p[1]), float(p[2])))
    return dets, ms


def run_sep(files, sensor):
    sigma = sensor["psf_sigma_px"]
    win_sigma = math.sqrt(sigma * sigma + 1.0 / 12.0)
    # SEP's matched filter: the PSF sampled on a small grid.
    r = max(1, int(math.ceil(2.5 * sigma)))
    g = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    kernel = np.outer(g, g)
    dets, seconds = {}, []
    for path in files:
        data = fits.getdata(path).astype(np.float64)
        start = time.thread_time()
        bkg = sep.Background(data, bw=BACK_CELL_PX, bh=BACK_CELL_PX, fw=3, fh=3)
        sub = data - bkg.back()
        objs = sep.extract(sub, 5.0, err=bkg.rms(), minarea=3, filter_kernel=kernel)
        x, y, _ = sep.winpos(sub, objs["x"], objs["y"], np.full(len(objs), win_sigma))
        seconds.append(time.thread_time() - start)
        dets[os.path.basename(path)] = list(zip(x, y))
    return dets, 1e3 * float(np.median(seconds))


def run_sep_forced(files, sensor, truth):
    """SEP's windowed centroid started at every true source's nearest pixel
    centre (as a detection peak would be): the centroid estimator alone, with
    no detection losses or selection effects."""
    sigma = sensor["psf_sigma_px"]
    win_sigma = math.sqrt(sigma * sigma + 1.0 / 12.0)
    dets = {}
    for path in files:
        data = fits.getdata(path).astype(np.float64)
        bkg = sep.Background(data, bw=BACK_CELL_PX, bh=BACK_CELL_PX, fw=3, fh=3)
        sub = data - bkg.back()
        sources = truth[os.path.basename(path)]
        x0 = np.array([round(s[0]) for s in sources], dtype=np.float64)
        y0 = np.array([round(s[1]) for s in sources], dtype=np.float64)
        x, y, _ = sep.winpos(sub, x0, y0, np.full(len(sources), win_sigma))
        dets[os.path.basename(path)] = list(zip(x, y))
    return dets, float("nan")


def run_sextractor(files, sensor, work):
    exe = shutil.which("source-extractor") or shutil.which("sex")
    if exe is None:
        return None, float("nan")
    cfg = os.path.join(work, "sex")
    os.makedirs(cfg, exist_ok=True)
    sigma = sensor["psf_sigma_px"]
    r = max(1, int(math.ceil(2.5 * sigma)))
    with open(os.path.join(cfg, "psf.conv"), "w") as f:
        f.write("CONV NORM\n")
        for j in range(-r, r + 1):
            f.write(" ".join(f"{math.exp(-0.5 * (i * i + j * j) / sigma ** 2):.6f}"
                             for i in range(-r, r + 1)) + "\n")
    with open(os.path.join(cfg, "params.txt"), "w") as f:
        f.write("XWIN_IMAGE\nYWIN_IMAGE\nFLUX_AUTO\n")
    dets, seconds = {}, 0.0
    for path in files:
        cat = os.path.join(cfg, "out.cat")
        start = time.perf_counter()
        subprocess.run([exe, path, "-CATALOG_NAME", cat, "-CATALOG_TYPE", "ASCII",
                        "-PARAMETERS_NAME", os.path.join(cfg, "params.txt"),
                        "-FILTER", "Y", "-FILTER_NAME", os.path.join(cfg, "psf.conv"),
                        "-DETECT_THRESH", "3.0", "-DETECT_MINAREA", "3",
                        "-BACK_SIZE", str(BACK_CELL_PX), "-BACK_FILTERSIZE", "3",
                        "-GAIN", str(sensor["gain_e_per_dn"]),
                        "-SATUR_LEVEL", str(sensor["saturation_dn"]),
                        "-CHECKIMAGE_TYPE", "NONE", "-VERBOSE_TYPE", "QUIET",
                        "-NTHREADS", "1"],
                       check=True, capture_output=True, cwd=cfg)
        seconds += time.perf_counter() - start
        rows = []
        with open(cat) as f:
            for line in f:
                if line.strip() and not line.startswith("#"):
                    p = line.split()
                    # SExtractor counts pixels from 1; irtrack and SEP from 0.
                    rows.append((float(p[0]) - 1.0, float(p[1]) - 1.0))
        dets[os.path.basename(path)] = rows
    return dets, 1e3 * seconds / len(files)


def compare_speed_on_dataset(helper, dataset, camera, every):
    """ms per frame of irtrack and SEP on the same reference frames."""
    frames_dir = os.path.join(dataset, camera, "frames")
    files = sorted(os.path.join(frames_dir, f) for f in os.listdir(frames_dir)
                   if f.endswith(".fits"))[::every]
    if not files:
        sys.exit(f"compare_sep_sextractor: no FITS frames in {frames_dir}")
    header = fits.getheader(files[0])
    sensor = {"psf_sigma_px": float(header["PSFSIG"]), "gain_e_per_dn": float(header["GAIN"]),
              "saturation_dn": float(header["SATURATE"])}
    out = subprocess.run([helper, "detect", "--sigma", str(sensor["psf_sigma_px"]), "--gain",
                          str(sensor["gain_e_per_dn"]), "--saturation",
                          str(sensor["saturation_dn"])] + files,
                         check=True, capture_output=True, text=True).stdout
    ir = {}
    for line in out.splitlines():
        if line.startswith("# ms_per_frame_mean"):
            ir["mean"] = float(line.split()[-1])
        elif line.startswith("# ms_per_frame"):
            ir["median"] = float(line.split()[-1])
    sigma = sensor["psf_sigma_px"]
    win_sigma = math.sqrt(sigma * sigma + 1.0 / 12.0)
    r = max(1, int(math.ceil(2.5 * sigma)))
    g = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    kernel = np.outer(g, g)
    seconds = []
    sep.set_extract_pixstack(10000000)
    for path in files:
        data = fits.getdata(path).astype(np.float64)
        start = time.thread_time()
        bkg = sep.Background(data, bw=BACK_CELL_PX, bh=BACK_CELL_PX, fw=3, fh=3)
        sub = data - bkg.back()
        try:
            objs = sep.extract(sub, 5.0, err=bkg.rms(), minarea=3, filter_kernel=kernel)
            sep.winpos(sub, objs["x"], objs["y"], np.full(len(objs), win_sigma))
        except Exception as e:  # a saturated plume can overflow SEP's buffers
            print(f"  SEP failed on {os.path.basename(path)}: {e}")
        seconds.append(time.thread_time() - start)
    sep_median, sep_mean = 1e3 * float(np.median(seconds)), 1e3 * float(np.mean(seconds))
    print(f"{len(files)} reference frames of {dataset}/{camera} ({data.shape[1]}x{data.shape[0]}):")
    print(f"  irtrack  median {ir['median']:7.3f} ms/frame  mean {ir['mean']:7.3f} ms/frame")
    print(f"  SEP      median {sep_median:7.3f} ms/frame  mean {sep_mean:7.3f} ms/frame")
    print(f"  SEP / irtrack: {sep_median / ir['median']:.1f}x (median), "
          f"{sep_mean / ir['mean']:.1f}x (mean)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("helper", help="path of the detect_fits_helper binary")
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--sources", type=int, default=25)
    ap.add_argument("--sigmas", default="0.5,1.0,1.5")
    ap.add_argument("--snrs", default="10,20,50")
    ap.add_argument("--work", default=None, help="keep the frames here")
    ap.add_argument("--no-sextractor", action="store_true")
    ap.add_argument("--dataset", default=None, help="speed on this dataset's FITS frames")
    ap.add_argument("--camera", default="sat1")
    ap.add_argument("--every", type=int, default=1)
    args = ap.parse_args()
    if args.dataset:
        compare_speed_on_dataset(args.helper, args.dataset, args.camera, args.every)
        return
    base = args.work or tempfile.mkdtemp(prefix="irtrack_sep_")
    print(f"{'sigma':>5} {'snr':>5} {'method':<11} {'n':>5} {'miss':>4} {'false':>5} "
          f"{'bias_u':>8} {'bias_v':>8} {'rms_px':>8} {'crlb_px':>8} {'ratio':>6} {'ms/frame':>9}")
    try:
        for sigma in [float(s) for s in args.sigmas.split(",")]:
            for snr in [float(s) for s in args.snrs.split(",")]:
                work = os.path.join(base, f"s{sigma}_snr{snr}")
                subprocess.run([args.helper, "generate", work, "--frames", str(args.frames),
                                "--sigma", str(sigma), "--snr", str(snr), "--sources",
                                str(args.sources), "--seed", "7"], check=True)
                truth, sensor = read_truth(work)
                files = sorted(os.path.join(work, f) for f in truth)
                results = [("irtrack",) + run_irtrack(args.helper, work, files, sensor),
                           ("SEP winpos",) + run_sep(files, sensor),
                           ("SEP forced",) + run_sep_forced(files, sensor, truth)]
                if not args.no_sextractor:
                    dets, ms = run_sextractor(files, sensor, work)
                    if dets is not None:
                        results.append(("SExtr XWIN", dets, ms))
                for name, dets, ms in results:
                    s = score(truth, dets)
                    if s["n"] == 0:
                        print(f"{sigma:5.2f} {snr:5.0f} {name:<11} {0:5d} {s['missed']:4d}")
                        continue
                    print(f"{sigma:5.2f} {snr:5.0f} {name:<11} {s['n']:5d} {s['missed']:4d} "
                          f"{s['false']:5d} {s['bias_u']:+8.4f} {s['bias_v']:+8.4f} "
                          f"{s['rms']:8.4f} {s['crlb']:8.4f} {s['ratio']:6.3f} {ms:9.2f}")
                sys.stdout.flush()
    finally:
        if args.work is None:
            shutil.rmtree(base, ignore_errors=True)


if __name__ == "__main__":
    main()
