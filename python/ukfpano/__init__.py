"""ukfpano: camera orientation from IMU data (quaternion UKF) and panoramas, numpy in and out.

The C++ libraries of the `ukfpano` CLI, called directly (docs/python.md): the same loaders,
the same filter path as `ukfpano estimate`, the same renderer as `ukfpano render`, and the
same errors (``InputError`` for a bad file carries the CLI's one-line message).

Arrays: float64 for times (s), rates (rad/s), specific force (g), quaternions (w, x, y, z,
Hamilton, ``q_world_body`` rotates body vectors into the world) and matrices; uint8 for
images. Frames and axes: docs/conventions.md.
"""

from __future__ import annotations

import os
from typing import NamedTuple, Optional, Union

import numpy as np

from ._ukfpano import (
    AlignmentRefused,
    Calibration,
    Camera,
    FilterParams,
    InputError,
    NoVulkanDevice,
    OrientationEstimate,
    OrientationFilter,
    PreparedImu,
    VulkanError,
    estimate,
    evaluate,
    frame_rotations,
    load_rotations,
    prepare_imu,
    roll_pitch_yaw,
    run_filter,
)
from . import _ukfpano

__all__ = [
    "AlignmentRefused",
    "Calibration",
    "Camera",
    "CameraFrames",
    "FilterParams",
    "ImuLog",
    "InputError",
    "NoVulkanDevice",
    "OrientationEstimate",
    "OrientationFilter",
    "PreparedImu",
    "RawImuLog",
    "ViconLog",
    "VulkanError",
    "align",
    "estimate",
    "evaluate",
    "frame_rotations",
    "load_camera",
    "load_ese650_imu",
    "load_euroc_imu",
    "load_gcsv",
    "load_gopro_imu",
    "load_imu",
    "load_imu_csv",
    "load_rotations",
    "load_vicon",
    "prepare_imu",
    "refine",
    "render",
    "roll_pitch_yaw",
    "run_filter",
]

PathLike = Union[str, "os.PathLike[str]"]


class RawImuLog(NamedTuple):
    """An ESE650 recording as stored: raw 10-bit A/D counts (as float64)."""

    t: np.ndarray  #: (N,) s, Unix seconds
    gyro: np.ndarray  #: (N, 3) counts, Wx Wy Wz
    accel: np.ndarray  #: (N, 3) counts, Ax Ay Az


class ImuLog(NamedTuple):
    """An IMU log in physical units, body frame."""

    t: np.ndarray  #: (N,) s
    gyro: np.ndarray  #: (N, 3) rad/s
    accel: np.ndarray  #: (N, 3) g (specific force: about +1 g up at rest)


class ViconLog(NamedTuple):
    """Vicon ground truth with its faults marked invalid."""

    t: np.ndarray  #: (N,) s
    q_world_body: np.ndarray  #: (N, 4) w, x, y, z
    valid: np.ndarray  #: (N,) bool: False for NaN frames, non-rotations, marker swaps
    faults: list  #: one dict per fault interval (source, channel, kind, t_start, t_end, ...)


class CameraFrames(NamedTuple):
    """Camera frames with their stamps (frame ts was captured at ts - offset)."""

    frames: np.ndarray  #: (K, H, W, 4) uint8 RGBA
    ts: np.ndarray  #: (K,) s, camera clock


def load_ese650_imu(path: PathLike) -> RawImuLog:
    """ESE650 ``imuRawN.mat``: raw counts, for ``estimate(..., calibration=Calibration.shipped())``."""
    return RawImuLog(*_ukfpano.load_ese650_imu(path))


def load_imu(path: PathLike) -> ImuLog:
    """Any IMU log in physical units (CSV, Gyroflow .gcsv, EuRoC imu0/data.csv, GoPro MP4),
    detected from its first bytes as the CLI's ``--imu`` does (the .mat: ``load_ese650_imu``)."""
    return ImuLog(*_ukfpano.load_imu(path))


def load_imu_csv(path: PathLike) -> ImuLog:
    """CSV ``t,gx,gy,gz,ax,ay,az`` (rad/s, m/s^2, as ``ukfpano export-imu`` writes it)."""
    return ImuLog(*_ukfpano.load_imu_csv(path))


def load_gcsv(path: PathLike) -> ImuLog:
    """Gyroflow ``.gcsv``, in the camera axes its ``orientation`` names."""
    return ImuLog(*_ukfpano.load_gcsv(path))


def load_euroc_imu(path: PathLike) -> ImuLog:
    """EuRoC/ASL ``imu0/data.csv`` (sensor frame taken as the body frame)."""
    return ImuLog(*_ukfpano.load_euroc_imu(path))


def load_gopro_imu(path: PathLike) -> ImuLog:
    """The GPMF telemetry of a GoPro MP4, on the MP4 timeline."""
    return ImuLog(*_ukfpano.load_gopro_imu(path))


def load_vicon(path: PathLike) -> ViconLog:
    """ESE650 ``viconRotN.mat``: R_world_body as quaternions, faults marked invalid (as the CLI)."""
    return ViconLog(*_ukfpano.load_vicon(path))


def load_camera(path: PathLike) -> CameraFrames:
    """Camera frames: ``camN.mat``, a video file, or an image folder with ``times.csv``."""
    return CameraFrames(*_ukfpano.load_camera(path))


def _camera_for(frames: np.ndarray, camera: Union[Camera, str, None], lens: Optional[PathLike]) -> Camera:
    """The camera model for `frames` (K, H, W, C): a Camera, a default model by name, or a lens file."""
    if lens is not None:
        if camera is not None:
            raise ValueError("camera, lens: give one of them, not both")
        return Camera.from_lens_file(lens)
    if isinstance(camera, Camera):
        return camera
    shape = np.shape(frames)
    if len(shape) != 4:
        raise ValueError(f"frames: expected shape (K, H, W, 3) or (K, H, W, 4), got {tuple(shape)}")
    return Camera(camera or "pinhole", width=shape[2], height=shape[1])


def render(
    frames: np.ndarray,
    R_world_cam: np.ndarray,
    *,
    width: int = 2048,
    height: Optional[int] = None,
    projection: str = "equirect",
    lat_max_deg: float = 75.0,
    camera: Union[Camera, str, None] = None,
    lens: Optional[PathLike] = None,
    blend: str = "feather",
    sharpen: float = 0.1,
    device: Union[int, str, None] = None,
) -> np.ndarray:
    """Stitch frames into a panorama, as ``ukfpano render`` does.

    frames: (K, H, W, 3 or 4) uint8; R_world_cam: (K, 3, 3) float64, the rotation of each frame
    (``frame_rotations`` slerps them from a rotation log as the CLI does). camera: a ``Camera``
    or the name of a default model (``"pinhole"``, ``"equiangular"``) for 320 x 240 frames; lens:
    an OpenCV calibration file instead. projection: ``"equirect"`` (height W/2) or
    ``"cylindrical"`` (latitude clamped to lat_max_deg); blend: ``"feather"``, ``"latest"`` or
    ``"multiband"`` (panoramas of at most 16384 x 8192); sharpen: the interpolation prefilter
    (``--sharpen``). device: None (the Vulkan device, else the CPU reference), ``"cpu"`` (the
    CPU reference) or a Vulkan device index.

    Returns the panorama (height, width, 4) uint8 RGBA, alpha 0 where no frame lands.
    """
    return _ukfpano._render(
        frames,
        R_world_cam,
        width=width,
        height=height,
        projection=projection,
        lat_max_deg=lat_max_deg,
        camera=_camera_for(frames, camera, lens),
        blend=blend,
        sharpen=sharpen,
        device=device,
    )


def align(
    frames: np.ndarray,
    ts: np.ndarray,
    t: np.ndarray,
    q_world_body: np.ndarray,
    valid: Optional[np.ndarray] = None,
    *,
    camera: Union[Camera, str, None] = None,
    lens: Optional[PathLike] = None,
    search_s: float = 1.0,
) -> dict:
    """The camera clock offset, as ``ukfpano align``: frame ts was captured at ts - offset_s.

    frames (K, H, W, 3 or 4) uint8 stamped ts (K,) s; the rotation log t (N,), q_world_body
    (N, 4), valid (N,) bool or None. Searches offsets in [-search_s, search_s]. Returns a dict
    (offset_s, uncertainty_s, confidence, pairs, evaluations); raises AlignmentRefused with
    the CLI's message when the motion does not determine it.
    """
    return _ukfpano._align(frames, ts, t, q_world_body, valid, _camera_for(frames, camera, lens), search_s)


def refine(
    frames: np.ndarray,
    ts: np.ndarray,
    t: np.ndarray,
    q_world_body: np.ndarray,
    valid: Optional[np.ndarray] = None,
    *,
    time_offset_s: float = 0.0,
    camera: Union[Camera, str, None] = None,
    lens: Optional[PathLike] = None,
) -> tuple:
    """Rotations corrected by image registration, as ``ukfpano refine`` (align::refineRotations).

    The prior log t (N,), q_world_body (N, 4), valid; frames stamped ts were captured at
    ts - time_offset_s on its clock. Returns (t, q_world_body, report): the prior's times with
    corrected rotations, and a dict of what registration did. Raises AlignmentRefused with the
    CLI's message when the frames give no result.
    """
    return _ukfpano._refine(frames, ts, t, q_world_body, valid, _camera_for(frames, camera, lens), time_offset_s)
