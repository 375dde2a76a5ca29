# SPDX-License-Identifier: MIT
"""irtrack: launch point, trajectory and impact of a ballistic target from the
infrared frames of staring cameras on geosynchronous satellites.

The C++ stages of the irtrack CLI, with NumPy arrays in and out:

    scn = irtrack.Scenario.load("data/scenarios/paper.yaml")
    for frame, truth in irtrack.render(scn, camera="sat1", frames=range(1000, 1100)):
        dets = irtrack.detect(frame, scn.cameras["sat1"], frame_index=truth["frame"])

Arrays of detections and tracks have the columns of the CLI's
detections.csv and tracks.csv; dicts of estimates and reports have the keys
of its estimate.yaml and report.yaml. docs/python.md is the guide.
"""
from __future__ import annotations

from typing import Any, Dict, Iterable, Iterator, Mapping, Optional, Tuple, Union

import numpy as np

from . import _irtrack
from ._irtrack import (  # noqa: F401  (the public API)
    DETECTIONS_DTYPE,
    TRACKS_DTYPE,
    Camera,
    Detector,
    Error,
    Estimate,
    InputError,
    RuntimeFailure,
    Scenario,
    ScenarioError,
    Tracker,
    encode_png,
    evaluate,
    find_burnout,
    list_frames,
    read_burnout,
    read_cameras,
    read_detections,
    read_frame,
    read_tracks,
    render_frame,
)
from ._dataset import Dataset  # noqa: F401

__version__: str = _irtrack.__version__

__all__ = [
    "DETECTIONS_DTYPE", "TRACKS_DTYPE",
    "Camera", "Dataset", "Detector", "Error", "Estimate", "InputError", "RuntimeFailure", "Scenario",
    "ScenarioError", "Tracker", "detect", "encode_png", "estimate", "evaluate", "find_burnout",
    "list_frames", "read_burnout", "read_cameras", "read_detections", "read_frame", "read_tracks",
    "render", "render_frame", "simulate",
]


def _scenario_cameras(self: Scenario) -> Dict[str, Camera]:
    """The scenario's cameras by id: pose, intrinsics and sensor, as `irtrack detect` knows them."""
    return {camera_id: self.camera(camera_id) for camera_id in self.camera_ids}


Scenario.cameras = property(_scenario_cameras)  # type: ignore[attr-defined]


def _columns_to_records(columns: Mapping[str, Any], string_fields: Iterable[str] = ()) -> np.ndarray:
    """A structured array from a dict of equal-length columns (in order)."""
    strings = set(string_fields)
    arrays = []
    for name, values in columns.items():
        if name in strings:
            arrays.append(np.asarray(values, dtype="U16"))
        else:
            arrays.append(np.asarray(values))
    return np.rec.fromarrays(arrays, names=list(columns.keys())).view(np.ndarray)


def simulate(scenario: Scenario, rate_hz: float = 10.0) -> Dict[str, Any]:
    """The truth of a scenario, as `irtrack simulate` writes it.

    Returns a dict:
      trajectory: structured array with truth/trajectory.csv's columns
        (t_s, x_m, y_m, z_m, vx_mps, vy_mps, vz_mps, lat_deg, lon_deg, alt_m,
        phase, mass_kg, thrust_n), sampled every 1 / rate_hz s;
      events: truth/events.yaml as a dict (launch, burnout, apogee, ...);
      tracks: {camera_id: structured array with <camera>/track.csv's columns
        (frame, t_s, u_px, v_px, in_fov, visible, range_m)}.
    """
    raw = _irtrack._simulate(scenario, rate_hz)
    trajectory = dict(raw["trajectory"])
    order = ["t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "lat_deg", "lon_deg", "alt_m",
             "phase", "mass_kg", "thrust_n"]
    return {
        "trajectory": _columns_to_records({k: trajectory[k] for k in order}, string_fields=["phase"]),
        "events": raw["events"],
        "tracks": {cid: _columns_to_records(cols) for cid, cols in raw["tracks"].items()},
    }


def render(
    scenario: Scenario,
    camera: Optional[str] = None,
    frames: Optional[Iterable[int]] = None,
) -> Iterator[Tuple[np.ndarray, Dict[str, Any]]]:
    """Renders frames of one camera: yields (uint16 array (height, width), truth dict).

    The counts equal those `irtrack render` writes for the same scenario and
    frame (encode_png gives its PNG bytes). `camera` may be omitted when the
    scenario has one camera; `frames` defaults to all of the camera's frames.
    Each frame is a new array; the truth dict has truth.csv's keys and more
    (emit_time_s, range_m, transmission, peak_e, drawn, ...).
    """
    ids = scenario.camera_ids
    if camera is None:
        if len(ids) != 1:
            raise ValueError(f"render: give camera= (one of {', '.join(ids)})")
        camera = ids[0]
    if frames is None:
        frames = range(scenario.camera(camera).num_frames)
    for k in frames:
        yield render_frame(scenario, camera, int(k))


def detect(
    frame: np.ndarray,
    camera: Camera,
    *,
    frame_index: int = 0,
    t_s: Optional[float] = None,
    options: Optional[Mapping[str, Any]] = None,
    **kwargs: Any,
) -> np.ndarray:
    """Detections of one frame as a structured array with detections.csv's columns.

    `frame` is any 2-D array of uint16 counts (a C-contiguous one is read
    without a copy) or float32 counts in DN in [0, 65535]; `camera` says its
    PSF, gain and saturation (a scenario's camera, or Camera(...) for your
    own frames). Options are DetectOptions' fields (threshold_snr, min_snr,
    limb_exclusion_px, ...), as a dict `options` or as keywords. For many
    frames, make one Detector and reuse it.
    """
    merged = dict(options or {})
    merged.update(kwargs)
    return Detector(camera, **merged).detect(frame, frame_index=frame_index, t_s=t_s)


def estimate(
    tracks: Mapping[str, np.ndarray],
    scenario: Scenario,
    *,
    cameras: Optional[Mapping[str, Camera]] = None,
    burnout: Union[None, float, Mapping[str, Any], Iterable[Mapping[str, Any]]] = None,
    method: str = "subpixel",
    window: Optional[str] = None,
    model: str = "ballistic",
) -> Estimate:
    """Fits the trajectory to tracks and predicts the impact, as `irtrack estimate`.

    tracks: {camera_id: tracks array} (irtrack.Tracker.tracks() or read_tracks).
    scenario: its estimate: section configures the fit; its sim section the
      gravity, atmosphere and terminal altitude.
    cameras: {camera_id: Camera} with poses (default: the scenario's).
    burnout: a time [s], a burnout dict (find_burnout, read_burnout) or a list
      of them (one per camera, combined as the CLI combines them); None finds
      it in each camera's tracks.
    method: "subpixel" or "paper"; window: as --window; model: "ballistic"
      or "boost" (the powered flight from the plume).
    """
    if not isinstance(tracks, Mapping):
        raise TypeError("tracks must be a mapping {camera_id: tracks array} "
                        f"(e.g. {{'sat1': irtrack.read_tracks(path)}}), not {type(tracks).__name__}")
    if cameras is not None and not isinstance(cameras, Mapping):
        raise TypeError(f"cameras must be a mapping {{camera_id: Camera}}, not {type(cameras).__name__}")
    if burnout is not None and not isinstance(burnout, (int, float, Mapping)):
        burnout = list(burnout)
    return _irtrack.estimate(dict(tracks), scenario, cameras=None if cameras is None else dict(cameras),
                             burnout=dict(burnout) if isinstance(burnout, Mapping) else burnout,
                             method=method, window=window, model=model)
