# SPDX-License-Identifier: MIT
"""The rendered FITS frames in astropy: no warning, time keys, and a celestial
WCS that agrees with irtrack's own directions (< 0.01 px) and with astropy's
own ITRS -> GCRS of the same Earth-fixed lines of sight (< 0.1 px)."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import irtrack
from conftest import FRAME_INDICES

astropy = pytest.importorskip("astropy")
from astropy import units as u  # noqa: E402
from astropy.coordinates import GCRS, ITRS, CartesianRepresentation  # noqa: E402
from astropy.io import fits  # noqa: E402
from astropy.time import Time  # noqa: E402
from astropy.utils import iers  # noqa: E402
from astropy.wcs import WCS  # noqa: E402

C = 299792458.0
OMEGA = 7.2921150e-5  # rad/s, the rate of sim/frames.h


def grid(camera, n=7):
    us = np.linspace(-0.5, camera.width_px - 0.5, n)
    vs = np.linspace(-0.5, camera.height_px - 0.5, n)
    return [(a, b) for a in us for b in vs]


def angle_px(a, b, camera):
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    f = np.sqrt(camera.intrinsics["fx_px"] * camera.intrinsics["fy_px"])
    return np.arctan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b)) * f


def header_of(cli_dataset, camera_id, k):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # astropy opens it without a single warning
        with fits.open(cli_dataset / camera_id / "frames" / f"{k:06d}.fits") as hdul:
            header = hdul[0].header.copy()
        wcs = WCS(header)
    return header, wcs


def test_fits_frames_carry_time_and_open_without_warnings(paper, cli_dataset):
    for camera_id in paper.camera_ids:
        for k in FRAME_INDICES:
            h, wcs = header_of(cli_dataset, camera_id, k)
            assert h["TIMESYS"] == "UTC" and "EPOCH" not in h and h["EPOCHUTC"] == "2030-01-01T00:00:00Z"
            t = Time(h["DATE-OBS"], scale="utc")
            assert (t - Time("2030-01-01T00:00:00", scale="utc")).sec == pytest.approx(h["T_S"], abs=1e-6)
            assert h["MJD-OBS"] == pytest.approx(t.mjd, abs=1e-9)
            assert h["EXPTIME"] > 0
            assert list(wcs.wcs.ctype) == ["RA---TAN", "DEC--TAN"]
            assert h["WCSRESPX"] < 0.001


def test_wcs_agrees_with_irtracks_own_directions(paper, cli_dataset):
    for camera_id in paper.camera_ids:
        camera = paper.cameras[camera_id]
        h, wcs = header_of(cli_dataset, camera_id, FRAME_INDICES[-1])
        worst = 0.0
        for (pu, pv) in grid(camera):
            sky = wcs.pixel_to_world(pu, pv)  # astropy's pixel convention is irtrack's (0-based centres)
            d_wcs = sky.cartesian.xyz.value
            d_own = irtrack._irtrack._celestial_direction(camera, pu, pv, h["DATE-OBS"] + "Z")
            worst = max(worst, angle_px(d_wcs, d_own, camera))
        print(f"own {camera_id}: {worst:.5f} px")
        assert worst < 0.01, f"{camera_id}: {worst:.4f} px"


def test_wcs_agrees_with_astropys_itrs_to_gcrs(paper, cli_dataset):
    iers.conf.auto_download = False
    iers.conf.iers_degraded_accuracy = "ignore"  # past the IERS tables: UT1 - UTC = 0, as irtrack assumes
    for camera_id in paper.camera_ids:
        camera = paper.cameras[camera_id]
        h, wcs = header_of(cli_dataset, camera_id, FRAME_INDICES[0])
        t = Time(h["DATE-OBS"], scale="utc")
        r = camera.cam_from_ecef
        fx, fy, cx, cy = (camera.intrinsics[k] for k in ("fx_px", "fy_px", "cx_px", "cy_px"))
        sat = camera.position_ecef_m
        beta_ecef = np.cross([0.0, 0.0, OMEGA], sat) / C
        worst = 0.0
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # astropy: polar motion past its table, leap seconds
            for (pu, pv) in grid(camera, 5):
                # irtrack's pinhole (docs/formats.md): the apparent line of sight in ECEF.
                los = r.T @ np.array([(pu - cx) / fx, (pv - cy) / fy, 1.0])
                los /= np.linalg.norm(los)
                catalog_ecef = los - beta_ecef  # the satellite's aberration removed (first order)
                # astropy's ITRS -> GCRS of the Earth-fixed direction: a far point minus the origin.
                far = ITRS(CartesianRepresentation(*(catalog_ecef * 1e6), unit=u.m), obstime=t)
                g = far.transform_to(GCRS(obstime=t)).cartesian.xyz.to_value(u.m)
                sky = wcs.pixel_to_world(pu, pv).cartesian.xyz.value
                worst = max(worst, angle_px(g, sky, camera))
        print(f"astropy {camera_id}: {worst:.4f} px")
        assert worst < 0.1, f"{camera_id}: {worst:.4f} px"
