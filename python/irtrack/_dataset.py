# SPDX-License-Identifier: MIT
"""irtrack.Dataset: a directory written by `irtrack render` as a sequence of
(frame, label) pairs, usable as a PyTorch-style map dataset (len and
integer indexing) without depending on torch."""
from __future__ import annotations

import csv
import operator
import os
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _irtrack

_TRUTH_FLOATS = ("t_s", "u_px", "v_px", "centroid_u_px", "centroid_v_px", "signal_e", "background_e",
                 "peak_snr")


def _read_truth(path: str) -> Dict[int, Dict[str, Any]]:
    """<camera>/truth.csv as {frame: row}; in_fov and visible are 0/1 there."""
    rows: Dict[int, Dict[str, Any]] = {}
    with open(path, newline="") as f:
        for line, row in enumerate(csv.DictReader(f), start=2):
            try:
                label: Dict[str, Any] = {"frame": int(row["frame"])}
                for key in _TRUTH_FLOATS:
                    label[key] = float(row[key])
                for key in ("in_fov", "visible"):
                    if row[key] not in ("0", "1"):
                        raise ValueError(f"{key} = {row[key]!r} (expected 0 or 1)")
                    label[key] = row[key] == "1"
                label["phase"] = row["phase"]
            except (KeyError, TypeError, ValueError) as e:
                raise _irtrack.InputError(f"{path}:{line}: {e}") from None
            rows[label["frame"]] = label
    return rows


class Dataset(Sequence):
    """A rendered dataset: ds[i] is (frame: uint16 array (height, width), label: dict).

    Items run over the cameras (in cameras.yaml's order, or `cameras`), each
    camera's frames by index. The label holds the camera id, the frame's
    truth.csv row (frame, t_s, u_px, v_px, centroid_u_px, ..., phase) and the
    frame file. `format` picks the frames to read: auto, png, fits or hdf5.
    Frames are read on access (the GIL is released while a file decodes), so
    a DataLoader's workers read in parallel.
    """

    def __init__(self, path: Union[str, os.PathLike], *, cameras: Optional[Sequence[str]] = None,
                 format: str = "auto") -> None:
        if isinstance(cameras, str):
            raise TypeError("cameras is a list of camera ids, e.g. cameras=['sat1']")
        self._setup(os.fspath(path), None if cameras is None else list(cameras), format)

    def _setup(self, path: str, cameras: Optional[List[str]], format: str) -> None:
        self.path = path
        self.format = format
        self._wanted = cameras
        cameras_yaml = os.path.join(self.path, "cameras.yaml")
        self.cameras: Dict[str, _irtrack.Camera] = _irtrack.read_cameras(cameras_yaml)
        ids = list(self.cameras) if cameras is None else list(cameras)
        for camera_id in ids:
            if camera_id not in self.cameras:
                raise KeyError(f"{cameras_yaml}: no camera '{camera_id}' (the cameras are "
                               f"{', '.join(self.cameras)})")
        self.camera_ids: List[str] = ids
        self._items: List[Tuple[str, Dict[str, Any]]] = []
        self._truth: Dict[str, Dict[int, Dict[str, Any]]] = {}
        for camera_id in ids:
            frames_dir = os.path.join(self.path, camera_id, "frames")
            truth_csv = os.path.join(self.path, camera_id, "truth.csv")
            self._truth[camera_id] = _read_truth(truth_csv) if os.path.exists(truth_csv) else {}
            for item in _irtrack.list_frames(frames_dir, format):
                self._items.append((camera_id, item))

    def __len__(self) -> int:
        return len(self._items)

    # Picklable (DataLoader workers started with spawn or forkserver): the
    # state is the path and the selection; the rest is read again.
    def __getstate__(self) -> Dict[str, Any]:
        return {"path": self.path, "cameras": self._wanted, "format": self.format}

    def __setstate__(self, state: Dict[str, Any]) -> None:
        self._setup(state["path"], state["cameras"], state["format"])

    def __getitem__(self, index: int) -> Tuple[np.ndarray, Dict[str, Any]]:  # type: ignore[override]
        if isinstance(index, slice) or isinstance(index, float):
            raise TypeError("Dataset indices are integers (iterate, or index one item at a time)")
        n = len(self._items)
        i = operator.index(index)
        if i < 0:
            i += n
        if not 0 <= i < n:
            raise IndexError(f"Dataset index {index} out of range ({n} items)")
        camera_id, item = self._items[i]
        frame, t_s = _irtrack.read_frame(item)
        label: Dict[str, Any] = {"camera": camera_id, "frame": item["index"], "path": item["path"]}
        if t_s is not None:
            label["t_s"] = t_s
        truth = self._truth[camera_id].get(item["index"])
        if truth is not None:
            label.update(truth)
        return frame, label

    def __iter__(self) -> Iterator[Tuple[np.ndarray, Dict[str, Any]]]:
        for i in range(len(self)):
            yield self[i]

    def scenario(self) -> _irtrack.Scenario:
        """The dataset's scenario.yaml."""
        return _irtrack.Scenario.load(os.path.join(self.path, "scenario.yaml"))

    def truth(self, camera: str) -> Dict[int, Dict[str, Any]]:
        """A camera's truth.csv rows by frame index."""
        return self._truth[camera]

    def tracks(self, camera: str) -> np.ndarray:
        """A camera's tracks.csv (after `irtrack detect`)."""
        return _irtrack.read_tracks(os.path.join(self.path, camera, "tracks.csv"))

    def burnout(self, camera: str) -> Dict[str, Any]:
        """A camera's burnout.yaml (after `irtrack detect`)."""
        return _irtrack.read_burnout(os.path.join(self.path, camera, "burnout.yaml"))

    def __repr__(self) -> str:
        return f"<irtrack.Dataset {self.path}: {len(self)} frames of {', '.join(self.camera_ids)}>"
