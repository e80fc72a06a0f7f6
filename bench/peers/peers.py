#!/usr/bin/env python3
"""Peers for ukfpano, on the same inputs, in one run; writes docs/benchmarks.md.

Estimation: imufusion, ahrs (Madgwick, Mahony, EKF, UKF) and a filterpy UKF against Vicon on
ESE650 sets 1-9, each fed the same calibrated CSV streams that ukfpano exports (datasheet and
learned calibration), each peer's gain tuned on sets 1-9 by grid search, every estimate scored
by `ukfpano evaluate` (the same rules as ukfpano's own figures).
Rendering: OpenCV's spherical warper + feather blender and Hugin's nona against
`ukfpano render`, same frames, same rotations, same output size, PSNR against the world.
Registration: OpenCV's stitching pipeline (cv2.Stitcher, and cv2.detail given the true focal
length) on the 1 Hz fixture and on 10 Hz `ukfpano synth` frames, rotation error against Vicon
after one best global rotation, next to `ukfpano bench refine` when its JSON is given.
"""
import argparse
import datetime
import json
import os
import platform
import shlex
import subprocess
import sys
import time

import numpy as np
import scipy.io as sio
from scipy.spatial.transform import Rotation, Slerp

SETS = range(1, 10)
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# Options whose value is a path (relative ones are relative to the working directory).
PATH_OPTIONS = {"--ukfpano", "--data", "--work", "--out", "--bench-estimate-json",
                "--bench-render-json", "--bench-refine-json"}


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)


# ---------------------------------------------------------------- estimation peers
def tilt_quaternion(acc):
    """Hamilton (w, x, y, z) body->world with zero yaw whose body z-axis reading is `acc`."""
    a = acc / np.linalg.norm(acc)
    roll = np.arctan2(a[1], a[2])
    pitch = np.arctan2(-a[0], np.hypot(a[1], a[2]))
    q = Rotation.from_euler("ZYX", [0.0, pitch, roll]).as_quat()  # x, y, z, w
    return np.array([q[3], q[0], q[1], q[2]])


def run_imufusion(t, gyr, acc, gain):
    import imufusion
    ahrs = imufusion.Ahrs()
    s = imufusion.AhrsSettings()
    s.convention = imufusion.CONVENTION_NWU
    s.gain = gain
    s.gyroscope_range = 2000.0
    s.acceleration_rejection = 10.0
    s.magnetic_rejection = 0.0
    s.rejection_timeout = int(5 * 100)
    ahrs.set_settings(s)
    q = np.empty((len(t), 4))
    gd = np.degrees(gyr)
    ag = acc / 9.80665
    for i in range(len(t)):
        ahrs.set_sample_period(t[i] - t[i - 1] if i else 0.01)
        ahrs.update_no_magnetometer(gd[i], ag[i])
        q[i] = ahrs.get_quaternion()
    return q


def run_ahrs(cls, t, gyr, acc, **params):
    f = cls(**params)
    q = np.empty((len(t), 4))
    q[0] = tilt_quaternion(acc[0])
    for i in range(1, len(t)):
        q[i] = f.updateIMU(q[i - 1], gyr[i], acc[i], dt=t[i] - t[i - 1])
    return q


def run_ahrs_update(cls, t, gyr, acc, **params):
    f = cls(frequency=100.0, **params)
    q = np.empty((len(t), 4))
    q[0] = tilt_quaternion(acc[0])
    for i in range(1, len(t)):
        q[i] = f.update(q[i - 1], gyr[i], acc[i], dt=t[i] - t[i - 1])
    return q


def run_filterpy(t, gyr, acc, q_noise, r_noise):
    """A filterpy UKF as its users write one: the quaternion itself is the state (additive
    sigma points, renormalised), gyro as control, normalised gravity as measurement."""
    from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

    def omega(w):
        x, y, z = w
        return np.array([[0, -x, -y, -z], [x, 0, z, -y], [y, -z, 0, x], [z, y, -x, 0]])

    def fx(q, dt, w):
        qn = (np.eye(4) + 0.5 * dt * omega(w)) @ q
        return qn / np.linalg.norm(qn)

    def hx(q):
        w, x, y, z = q / np.linalg.norm(q)
        # world up (0, 0, 1) in the body frame: R^T e_z
        return np.array([2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z])

    pts = MerweScaledSigmaPoints(4, alpha=1e-3, beta=2.0, kappa=0.0)
    ukf = UnscentedKalmanFilter(dim_x=4, dim_z=3, dt=0.01, fx=fx, hx=hx, points=pts)
    ukf.x = tilt_quaternion(acc[0])
    ukf.P *= 1e-3
    ukf.Q = np.eye(4) * q_noise
    ukf.R = np.eye(3) * r_noise
    q = np.empty((len(t), 4))
    q[0] = ukf.x
    for i in range(1, len(t)):
        dt = t[i] - t[i - 1]
        ukf.predict(dt=dt, w=gyr[i])
        ukf.update(acc[i] / np.linalg.norm(acc[i]))
        ukf.x /= np.linalg.norm(ukf.x)
        q[i] = ukf.x
    return q


def peers():
    from ahrs.filters import EKF, UKF, Madgwick, Mahony
    return {
        "imufusion": (lambda t, g, a, p: run_imufusion(t, g, a, p), [0.25, 0.5, 1.0, 2.0, 5.0, 10.0],
                      "gain"),
        "ahrs Madgwick": (lambda t, g, a, p: run_ahrs(Madgwick, t, g, a, gain=p),
                          [0.01, 0.033, 0.1, 0.3, 1.0], "beta"),
        "ahrs Mahony": (lambda t, g, a, p: run_ahrs(Mahony, t, g, a, k_P=p, k_I=0.1 * p),
                        [0.3, 1.0, 3.0, 10.0], "k_P (k_I = k_P / 10)"),
        "ahrs EKF": (lambda t, g, a, p: run_ahrs_update(EKF, t, g, a, noises=[p, 0.5 ** 2, 0.8 ** 2]),
                     [1e-3, 1e-2, 1e-1, 1.0], "gyro noise variance"),
        "ahrs UKF": (lambda t, g, a, p: run_ahrs_update(UKF, t, g, a, noises=[p, 0.5 ** 2, 0.8 ** 2]),
                     [1e-4, 1e-3, 1e-2], "gyro noise variance"),
        "filterpy UKF": (lambda t, g, a, p: run_filterpy(t, g, a, p, 0.05),
                         [1e-7, 1e-6, 1e-5, 1e-4], "Q (R = 0.05)"),
    }


def write_rot_csv(path, t, q):
    with open(path, "w") as f:
        f.write("t,qw,qx,qy,qz\n")
        for ti, qi in zip(t, q):
            n = qi / np.linalg.norm(qi)
            f.write("%.6f,%.9f,%.9f,%.9f,%.9f\n" % (ti, *n))


class Scorer:
    def __init__(self, ukfpano, data, work):
        self.ukfpano, self.data, self.work = ukfpano, data, work
        self.lag = {}

    def vicon(self, n):
        return os.path.join(self.data, "ese650/vicon/viconRot%d.mat" % n)

    def imu(self, n):
        return os.path.join(self.data, "ese650/imu/imuRaw%d.mat" % n)

    def score(self, n, t, q, conj=False):
        if conj:
            q = q * np.array([1, -1, -1, -1])
        path = os.path.join(self.work, "est%d.csv" % n)
        write_rot_csv(path, t, q)
        cmd = [self.ukfpano, "evaluate", "--rotations", path, "--vicon", self.vicon(n)]
        cmd += ["--lag", str(self.lag[n])] if n in self.lag else ["--imu", self.imu(n)]
        m = json.loads(run(cmd).stdout)
        self.lag[n] = m["vicon_lag_s"]
        return m["geodesic_mean_deg"]


def load_csv(path):
    d = np.loadtxt(path, delimiter=",", skiprows=1)
    return d[:, 0], d[:, 1:4], d[:, 4:7]


def estimation(args, scorer, log):
    streams = {}
    for calib in ("datasheet", "learned"):
        for n in SETS:
            path = os.path.join(args.work, "imu%d_%s.csv" % (n, calib))
            cmd = [args.ukfpano, "export-imu", "--imu", scorer.imu(n), "--out", path]
            if calib == "datasheet":
                cmd.append("--datasheet")
            run(cmd)
            streams[(calib, n)] = load_csv(path)
    rows = []
    for name, (fn, grid, param) in peers().items():
        if args.quick:
            grid = grid[len(grid) // 2: len(grid) // 2 + 1]
        # Quaternion convention: the one that scores better on set 1 (libraries differ).
        t, g, a = streams[("learned", 1)]
        q = fn(t, g, a, grid[len(grid) // 2])
        conj = scorer.score(1, t, q, conj=True) < scorer.score(1, t, q)
        for calib in ("datasheet", "learned"):
            best = None
            for p in grid:
                errs, samples, secs = [], 0, 0.0
                for n in SETS:
                    t, g, a = streams[(calib, n)]
                    t0 = time.perf_counter()
                    q = fn(t, g, a, p)
                    secs += time.perf_counter() - t0
                    samples += len(t)
                    errs.append(scorer.score(n, t, q, conj))
                mean = float(np.mean(errs))
                log("  %-14s %-9s %s=%g: mean %.2f deg" % (name, calib, param, p, mean))
                if best is None or mean < best["mean_deg"]:
                    best = {"peer": name, "calibration": calib, "param": param, "value": p,
                            "mean_deg": mean, "worst_deg": float(np.max(errs)),
                            "worst_set": int(np.argmax(errs)) + 1, "per_set_deg": errs,
                            "samples_per_s": samples / secs, "conjugated": conj}
            rows.append(best)
    # ukfpano on the very same CSV streams (its shipped filter parameters; the learned
    # calibration is the shipped one, learned on sets 1-9). The peers are causal filters, so
    # ukfpano runs its causal filter too (`--smooth off`; the smoother's figures are in
    # docs/filter.md).
    for calib in ("datasheet", "learned"):
        errs = []
        for n in SETS:
            path = os.path.join(args.work, "imu%d_%s.csv" % (n, calib))
            out = os.path.join(args.work, "ukf%d.csv" % n)
            run([args.ukfpano, "estimate", "--imu", path, "--smooth", "off", "--out", out])
            d = np.loadtxt(out, delimiter=",", skiprows=1)
            errs.append(scorer.score(n, d[:, 0], d[:, 1:5]))
        rows.append({"peer": "ukfpano UKF", "calibration": calib, "param": "shipped Q/R",
                     "value": "", "mean_deg": float(np.mean(errs)), "worst_deg": float(np.max(errs)),
                     "worst_set": int(np.argmax(errs)) + 1, "per_set_deg": errs,
                     "samples_per_s": None, "conjugated": False})
    # ukfpano's own path: the raw .mat counts, where flat-lined gyro channels are detected on
    # counts (on the CSV streams above ukfpano finds them through the inferred quantisation
    # step; the peers have no detector).
    errs = []
    for n in SETS:
        out = os.path.join(args.work, "ukfraw%d.csv" % n)
        run([args.ukfpano, "estimate", "--imu", scorer.imu(n), "--smooth", "off", "--out", out])
        d = np.loadtxt(out, delimiter=",", skiprows=1)
        errs.append(scorer.score(n, d[:, 0], d[:, 1:5]))
    rows.append({"peer": "ukfpano UKF on the raw .mat (fault detection on counts)",
                 "calibration": "learned", "param": "shipped Q/R", "value": "",
                 "mean_deg": float(np.mean(errs)), "worst_deg": float(np.max(errs)),
                 "worst_set": int(np.argmax(errs)) + 1, "per_set_deg": errs,
                 "samples_per_s": None, "conjugated": False})
    bench = json.loads(run([args.ukfpano, "bench", "estimate", "--json", "--samples", "1e6"]).stdout)
    for r in bench["results"]:
        if r["variant"] == "ukf_3d":
            for row in rows:
                if row["peer"].startswith("ukfpano UKF"):
                    row["samples_per_s"] = r["samples_per_s_median"]
    return rows


# ---------------------------------------------------------------- rendering peers
W, H = 2048, 1024
F, CX, CY = 160 / np.tan(np.radians(30)), 159.5, 119.5
# ukfpano axes (x forward, y left, z up) -> OpenCV (x right, y down, z forward).
C_CV = np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]], float)   # cam_ours = C_CV cam_cv
W_CV = np.array([[0, -1, 0], [0, 0, -1], [1, 0, 0]], float)  # world_cv = W_CV world_ours


def to_cv(R):
    """R_world_cam (ukfpano axes) -> OpenCV's camera rotation (cam_cv -> world_cv)."""
    return W_CV @ R @ C_CV


def from_cv(Rcv):
    """The inverse of to_cv: OpenCV's camera rotation -> R_world_cam in ukfpano axes."""
    return W_CV.T @ np.asarray(Rcv, float) @ C_CV.T


def camera_frames(data, cam_file, offset_s, vicon_file=None):
    """Frames (RGB) of a camN.mat file and R_world_cam at their capture times from Vicon (set
    8 unless `vicon_file` names another), for the frames whose capture time (ts - offset_s)
    Vicon covers."""
    m = sio.loadmat(cam_file)
    cam, ts = m["cam"], m["ts"].ravel()
    v = sio.loadmat(vicon_file or os.path.join(data, "ese650/vicon/viconRot8.mat"))
    rots, vts = v["rots"], v["ts"].ravel()
    ok = np.isfinite(rots).all(axis=(0, 1))
    slerp = Slerp(vts[ok], Rotation.from_matrix(np.moveaxis(rots[:, :, ok], 2, 0)))
    t = ts - offset_s
    inside = (t >= vts[ok][0]) & (t <= vts[ok][-1])
    R = slerp(t[inside]).as_matrix()  # R_world_cam at capture time
    frames = [np.ascontiguousarray(cam[:, :, :, k]) for k in np.flatnonzero(inside)]  # RGB
    return frames, R


def fixture_frames(data):
    return camera_frames(data, os.path.join(data, "synthetic/cam8_jordan_pond_1hz.mat"), 0.120)


def psnr(img_bgr, covered, world_bgr):
    d = img_bgr.astype(np.float64) - world_bgr.astype(np.float64)
    mse = (d[covered] ** 2).mean()
    return 10 * np.log10(255.0 ** 2 / mse)


def opencv_stitch(frames, R, W=W, H=H):
    """OpenCV's spherical warper + feather blender into a W x H panorama, in-process; returns
    the image, its coverage and the seconds of warping and blending (frames already loaded)."""
    import cv2
    K = np.array([[F, 0, CX], [0, F, CY], [0, 0, 1]], np.float32)
    t0 = time.perf_counter()
    warper = cv2.PyRotationWarper("spherical", W / (2 * np.pi))
    blender = cv2.detail_FeatherBlender(0.02)
    blender.prepare((-W // 2, 0, W, H))
    mask = np.full(frames[0].shape[:2], 255, np.uint8)
    for img, Rk in zip(frames, R):
        Rcv = to_cv(Rk).astype(np.float32)
        bgr = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
        corner, warped = warper.warp(bgr, K, Rcv, cv2.INTER_LINEAR, cv2.BORDER_REFLECT)
        _, wmask = warper.warp(mask, K, Rcv, cv2.INTER_NEAREST, cv2.BORDER_CONSTANT)
        x, y = corner
        h, w = warped.shape[:2]
        if x < -W // 2 or y < 0 or x + w > W // 2 or y + h > H:  # clip to the canvas
            x0, y0 = max(x, -W // 2), max(y, 0)
            x1, y1 = min(x + w, W // 2), min(y + h, H)
            warped = warped[y0 - y:y1 - y, x0 - x:x1 - x]
            wmask = wmask[y0 - y:y1 - y, x0 - x:x1 - x]
            x, y = x0, y0
        blender.feed(warped.astype(np.int16), wmask, (x, y))
    result, rmask = blender.blend(None, None)
    secs = time.perf_counter() - t0
    return np.clip(result, 0, 255).astype(np.uint8), rmask > 0, secs


def hugin_stitch(frames, R, work, W=W, H=H):
    """Hugin's nona into a W x H equirectangular TIFF; the frames are written as PNGs first
    (untimed); returns the image, its coverage and nona's whole-process seconds."""
    import cv2
    paths = []
    for k, img in enumerate(frames):
        p = os.path.abspath(os.path.join(work, "frame%05d.png" % k))  # nona: relative to the .pto
        cv2.imwrite(p, cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
        paths.append(p)
    lines = ["p f2 w%d h%d v360 n\"TIFF_m c:NONE\"" % (W, H), "m i0"]
    for p, Rk in zip(paths, R):
        d = Rk[:, 0]
        yaw = -np.degrees(np.arctan2(d[1], d[0]))
        pitch = np.degrees(np.arcsin(np.clip(d[2], -1, 1)))
        Rp = (Rotation.from_euler("ZY", [np.arctan2(d[1], d[0]), -np.arcsin(np.clip(d[2], -1, 1))])
              .as_matrix().T @ Rk)
        roll = np.degrees(np.arctan2(Rp[2, 1], Rp[1, 1]))  # sign found by PSNR: 33 dB vs 22
        lines.append("i w320 h240 f0 v60 r%.6f p%.6f y%.6f n\"%s\"" % (roll, pitch, yaw, p))
    pto = os.path.join(work, "frames.pto")
    with open(pto, "w") as f:
        f.write("\n".join(lines) + "\n")
    out = os.path.join(work, "nona")
    t0 = time.perf_counter()
    run(["nona", "-o", out, "-m", "TIFF", pto])
    secs = time.perf_counter() - t0
    img = cv2.imread(out + ".tif", cv2.IMREAD_UNCHANGED)
    covered = img[:, :, 3] > 0 if img.shape[2] == 4 else img.sum(axis=2) > 0
    return img[:, :, :3], covered, secs


def rendering(args, log):
    import cv2
    world = cv2.resize(cv2.imread(os.path.join(args.data, "worlds/jordan_pond_4096x2048.jpg")),
                       (W, H), interpolation=cv2.INTER_AREA)
    frames, R = fixture_frames(args.data)
    rows = []
    out = os.path.join(args.work, "ukfpano.png")
    t0 = time.perf_counter()
    run([args.ukfpano, "render", "--cam", os.path.join(args.data, "synthetic/cam8_jordan_pond_1hz.mat"),
         "--vicon", os.path.join(args.data, "ese650/vicon/viconRot8.mat"), "--time-offset", "0.120",
         "--out", out, "--width", str(W), "--exposure", "off"])  # the peers compensate nothing
    secs = time.perf_counter() - t0
    img = cv2.imread(out, cv2.IMREAD_UNCHANGED)
    rows.append({"tool": "ukfpano render (Vulkan, lavapipe)", "seconds": secs,
                 "psnr_db": psnr(img[:, :, :3], img[:, :, 3] > 0, world),
                 "what": "whole process: load, prefilter, render, write PNG"})
    img, cov, secs = opencv_stitch(frames, R)
    # OpenCV's spherical warper puts output pixel x at u = x (ukfpano, Hugin: x + 0.5), so it
    # is also scored against the world resampled half a pixel over.
    shifted = cv2.warpAffine(world, np.float32([[1, 0, 0.5], [0, 1, 0.5]]), (W, H),
                             flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
    rows.append({"tool": "OpenCV spherical warper + feather blender", "seconds": secs,
                 "psnr_db": psnr(img, cov, world), "psnr_half_pixel_db": psnr(img, cov, shifted),
                 "what": "in-process warp + blend only"})
    try:
        img, cov, secs = hugin_stitch(frames, R, args.work)
        rows.append({"tool": "Hugin nona", "seconds": secs, "psnr_db": psnr(img, cov, world),
                     "what": "whole process (TIFF, no seam blending)"})
    except (subprocess.CalledProcessError, FileNotFoundError) as e:
        log("nona failed: %s" % e)
    for r in rows:
        log("  %-45s %.2f s  %.2f dB" % (r["tool"], r["seconds"], r["psnr_db"]))
    return rows


# ---------------------------------------------------------------- registration peers
REG_TIMEOUT_S = 600
REG_THREADS = 2
# Frame sets: (name as `ukfpano bench refine` reports it, label in the doc).
REG_SETS = [("fixture_1hz", "1 Hz fixture"), ("synth_10hz", "10 Hz synth")]


def check_axes(R):
    """The conversion as OpenCV reads it: from_cv inverts to_cv, and OpenCV's spherical warper,
    given to_cv(R), sends the principal point to the panorama position of body +x and a pixel
    above it to that of body +z (README panorama convention: u = -azimuth, v = pi/2 -
    elevation at scale 1). Raises when either fails."""
    import cv2
    back = max(np.abs(from_cv(to_cv(Rk)) - Rk).max() for Rk in R)
    warper = cv2.PyRotationWarper("spherical", 1.0)
    K = np.array([[F, 0, CX], [0, F, CY], [0, 0, 1]], np.float32)
    worst = 0.0
    for Rk in R:
        for pixel, ray in (((CX, CY), (F, 0, 0)), ((CX, CY - 100), (F, 0, 100))):
            d = Rk @ (np.array(ray) / np.linalg.norm(ray))
            u, v = warper.warpPoint(pixel, K, to_cv(Rk).astype(np.float32))
            du = (u + np.arctan2(d[1], d[0]) + np.pi) % (2 * np.pi) - np.pi
            worst = max(worst, abs(du), abs(v - (np.pi / 2 - np.arcsin(np.clip(d[2], -1, 1)))))
    if back > 1e-12 or worst > 1e-4:
        raise RuntimeError("axis conversion check failed: round trip %.3g, warper %.3g rad" %
                           (back, worst))
    return back, worst


def gauge_free(R_est, R_true):
    """Geodesic errors (deg) of R_est_k against G R_true_k after the one best global rotation G
    (nearest rotation to sum_k R_est_k R_true_k^T)."""
    U, _, Vt = np.linalg.svd(sum(a @ b.T for a, b in zip(R_est, R_true)))
    G = U @ np.diag([1, 1, np.linalg.det(U @ Vt)]) @ Vt
    e = [np.degrees(np.arccos(np.clip((np.trace(a.T @ G @ b) - 1) / 2, -1, 1)))
         for a, b in zip(R_est, R_true)]
    return float(np.mean(e)), float(np.max(e))


def register_stitcher(imgs):
    """cv2.Stitcher, PANORAMA mode, default settings (ORB, focal estimated, wave correction);
    registration only (estimateTransform), no compositing."""
    import cv2
    st = cv2.Stitcher.create(cv2.Stitcher_PANORAMA)
    t0 = time.perf_counter()
    status = st.estimateTransform(imgs)
    secs = time.perf_counter() - t0
    if status != cv2.Stitcher_OK:
        raise RuntimeError("estimateTransform returned status %d" % status)
    cams = st.cameras()
    assert len(cams) == len(np.ravel(st.component()))
    return {"indices": [int(i) for i in np.ravel(st.component())], "seconds": secs,
            "R_cv": [np.asarray(c.R, float).tolist() for c in cams],
            "note": "estimated focal %.1f px (truth %.1f)" % (
                np.median([c.focal for c in cams]) / st.workScale(), F)}


def register_detail(imgs, adjuster, range_width=None):
    """cv2.detail given the true focal length: SIFT, best-of-2-nearest matching (all pairs, or
    the range matcher), largest connected set, homography estimate from the true K, bundle
    adjustment ("ray" or "reproj") with a refinement mask that leaves only the rotations free.
    BundleAdjusterRay ignores the mask (it always refines the focal length); the reprojection
    adjuster honours it."""
    import cv2
    t0 = time.perf_counter()
    sift = cv2.SIFT_create()
    feats = [cv2.detail.computeImageFeatures2(sift, im) for im in imgs]
    matcher = (cv2.detail_BestOf2NearestMatcher(False, 0.3) if range_width is None else
               cv2.detail_BestOf2NearestRangeMatcher(range_width, False, 0.3))
    p = matcher.apply2(feats)
    matcher.collectGarbage()
    # leaveBiggestComponent reports the kept set; the Python lists themselves stay whole, so
    # they are cut down here the way the C++ function cuts its own.
    n = len(imgs)
    idx = [int(i) for i in np.ravel(cv2.detail.leaveBiggestComponent(feats, p, 1.0))]
    sub_f, sub_p = [], []
    for a, i in enumerate(idx):
        feats[i].img_idx = a
        sub_f.append(feats[i])
        for b, j in enumerate(idx):
            m = p[i * n + j]
            m.src_img_idx, m.dst_img_idx = a, b
            sub_p.append(m)
    cams = []
    for _ in idx:
        c = cv2.detail.CameraParams()
        c.focal, c.ppx, c.ppy, c.aspect = F, CX, CY, 1.0
        c.R, c.t = np.eye(3), np.zeros((3, 1))  # the binding leaves them empty
        cams.append(c)
    ok, cams = cv2.detail_HomographyBasedEstimator(True).apply(sub_f, sub_p, cams)
    if not ok:
        raise RuntimeError("HomographyBasedEstimator failed")
    for c in cams:
        c.R = c.R.astype(np.float32)
    ba = {"ray": cv2.detail_BundleAdjusterRay,
          "reproj": cv2.detail_BundleAdjusterReproj}[adjuster]()
    ba.setConfThresh(1.0)
    ba.setRefinementMask(np.zeros((3, 3), np.uint8))  # rotations only: the focal stays F
    ok, cams = ba.apply(sub_f, sub_p, cams)
    secs = time.perf_counter() - t0
    if not ok:
        raise RuntimeError("%s bundle adjustment failed" % adjuster)
    focal = [c.focal for c in cams]
    if adjuster == "reproj" and max(abs(f - F) for f in focal) > 1e-6:
        raise RuntimeError("the adjuster changed the focal length (median %.3f px)" %
                           np.median(focal))
    return {"indices": idx, "seconds": secs,
            "R_cv": [np.asarray(c.R, float).tolist() for c in cams],
            "note": "%s matcher; focal %s" % (
                "all-pairs" if range_width is None else "range %d" % range_width,
                "fixed at %.1f px" % F if adjuster == "reproj" else
                "refined to %.1f px (median; %.1f-%.1f)" % (np.median(focal), min(focal),
                                                           max(focal)))}


def _capped_child(conn, fn, imgs, kw):
    import cv2
    cv2.setNumThreads(REG_THREADS)
    try:
        conn.send(fn(imgs, **kw))
    except Exception as e:  # reported in the table, not raised
        conn.send({"error": "%s: %s" % (type(e).__name__, e)})
    conn.close()


def run_capped(fn, imgs, **kw):
    """fn(imgs, **kw) in a forked child (frames already in memory there), killed after
    REG_TIMEOUT_S; returns its result, or {"error": why}."""
    import multiprocessing as mp
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_capped_child, args=(child, fn, imgs, kw))
    proc.start()
    child.close()
    try:
        if parent.poll(REG_TIMEOUT_S):
            out = parent.recv()
        else:
            proc.kill()
            out = {"error": "did not finish in %d s" % REG_TIMEOUT_S}
    except EOFError:
        out = None
    proc.join()
    return out if out is not None else {"error": "crashed (exit code %s)" % proc.exitcode}


def synth_frames(args, log):
    """10 Hz frames of Vicon set 8 in the Jordan Pond world by `ukfpano synth` (stamped on the
    Vicon clock), written to the work folder."""
    out = os.path.join(args.work, "synth8_10hz.mat")
    cmd = [args.ukfpano, "synth", "--vicon", os.path.join(args.data, "ese650/vicon/viconRot8.mat"),
           "--world", os.path.join(args.data, "worlds/jordan_pond_4096x2048.jpg"), "--rate", "10",
           "--out", out]
    try:
        run(cmd)
    except subprocess.CalledProcessError as e:
        log("synth on Vulkan failed (%s); CPU renderer" % e.stderr.strip().splitlines()[-1:])
        run(cmd + ["--cpu"])
    return camera_frames(args.data, out, 0.0)


def registration(args, log):
    import cv2
    sets = {"fixture_1hz": fixture_frames(args.data), "synth_10hz": synth_frames(args, log)}
    for frames, R in sets.values():
        check_axes(R)
    peers_ = [("cv2.Stitcher (PANORAMA, default settings)", register_stitcher, {}, {}),
              ("cv2.detail, true focal, BundleAdjusterRay", register_detail,
               {"adjuster": "ray"}, {"synth_10hz": {"range_width": 10}}),
              ("cv2.detail, focal fixed, BundleAdjusterReproj", register_detail,
               {"adjuster": "reproj"}, {"synth_10hz": {"range_width": 10}})]
    rows = []
    for name, _ in REG_SETS:
        frames, R = sets[name]
        imgs = [cv2.cvtColor(f, cv2.COLOR_RGB2BGR) for f in frames]
        for tool, fn, kw, per_set in peers_:
            out = run_capped(fn, imgs, **dict(kw, **per_set.get(name, {})))
            row = {"set": name, "tool": tool, "frames": len(frames)}
            if "error" in out:
                row["status"] = out["error"]
                log("  %-11s %-55s %s" % (name, tool, out["error"]))
            else:
                R_est = [from_cv(Rc) for Rc in out["R_cv"]]
                mean, worst = gauge_free(R_est, [R[i] for i in out["indices"]])
                row.update(registered=len(out["indices"]), seconds=out["seconds"], mean_deg=mean,
                           max_deg=worst, note=out["note"])
                log("  %-11s %-55s %d/%d frames, %.1f s, %.3f / %.3f deg" % (
                    name, tool, row["registered"], row["frames"], out["seconds"], mean, worst))
            rows.append(row)
    return rows


# ---------------------------------------------------------------- report
def bench_tables(estimate, render):
    L = ["", "## ukfpano bench estimate", "",
         "One thread; each recording filtered whole, one warm-up then %d timed runs (median, min, "
         "max). Device: %s." % (estimate["repeats"], estimate.get("machine", "?")), "",
         "| workload | variant | samples | samples/s (median) | min | max |",
         "| --- | --- | --- | --- | --- | --- |"]
    for r in estimate["results"]:
        L.append("| %s | %s | %d | %.0f | %.0f | %.0f |" % (
            r["workload"], r["variant"], r["samples"], r["samples_per_s_median"],
            r["samples_per_s_min"], r["samples_per_s_max"]))
    L += ["", "## ukfpano bench render", "",
          "Frames of the procedural world along a fixed sweep (%s), equirect, pinhole 320x240; one "
          "warm-up, then up to %d timed runs (one when a run takes over 10 s); time includes "
          "binning, staging, dispatch and readback, not file writing. Roofline: the same "
          "dispatch with only a list read and an add per pixel and frame. CPU reference where it "
          "takes under a minute. Device: %s." % (render["workload"]["motion"], render["repeats"],
                                                 render["device"]), "",
          "| frames | panorama | blend | samples | GPU median (min-max) | GPU samples/s | roofline | CPU reference | GPU speedup |",
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in render["results"]:
        g = r["gpu"]
        roof = "%.3f s" % r["roofline"]["median_s"] if "roofline" in r else "-"
        cpu = "%.2f s" % r["cpu_reference"]["median_s"] if "cpu_reference" in r else "-"
        speed = "%.1fx" % r["cpu_reference"]["gpu_speedup"] if "cpu_reference" in r else "-"
        L.append("| %d | %dx%d | %s | %.3g | %.3f s (%.3f-%.3f) | %.0f M | %s | %s | %s |" % (
            r["frames"], r["panorama"][0], r["panorama"][1], r["blend"], r["pixel_frame_samples"],
            g["median_s"], g["min_s"], g["max_s"], g["samples_per_s"] / 1e6, roof, cpu, speed))
    s = render["streaming"]
    L += ["", "Streaming (`render::Panorama`, %d frames into 2048x1024, latest): %.0f frames/s, "
          "%.0f frames/s with a snapshot after every frame." % (
              s["frames"], s["frames_per_s"], s["frames_per_s_with_snapshot"])]
    return L


def registration_tables(reg, refine=None):
    labels = dict(REG_SETS)
    frames = {r["set"]: r["frames"] for r in reg}
    L = ["", "## Image registration (Vicon set 8, Jordan Pond, pinhole 320x240)", "",
         "Per-frame camera rotations from the frames themselves, on the shared fixture "
         "(`cam8_jordan_pond_1hz.mat`, %s frames at 1 Hz) and on `ukfpano synth` frames of the "
         "same world and motion at 10 Hz (%s frames, Vicon clock), made in this run. Peers: "
         "OpenCV's `cv2.Stitcher` (PANORAMA mode, default settings: ORB features, focal length "
         "estimated, wave correction) and its `cv2.detail` pipeline given the true focal length "
         "(SIFT, best-of-2-nearest matching, confidence 0.3, on all pairs at 1 Hz and with the "
         "range matcher, 10 frames, at 10 Hz; largest connected set; homography-based estimate "
         "from the true K; bundle adjustment with a refinement mask that leaves only the "
         "rotations free). OpenCV's ray adjuster ignores that mask and refines the focal length "
         "anyway, so the pipeline is listed with it and with the reprojection adjuster, which "
         "honours the mask. Each peer runs in-process on frames already in memory, %d OpenCV "
         "threads, capped at %d s; its time covers registration only (features, matching, "
         "estimation, adjustment), not compositing. Error: geodesic angle against Vicon at each "
         "frame's capture time after the one best global rotation (the peers know neither "
         "gravity nor heading), mean and max over the registered frames." % (
             frames.get("fixture_1hz", "?"), frames.get("synth_10hz", "?"), REG_THREADS,
             REG_TIMEOUT_S)]
    ours = {}
    if refine:
        L += ["", "ukfpano: `ukfpano bench refine` (the IMU's UKF estimate as the prior, refined "
              "from the frames), %s thread%s; its time is the registration (pairs, detection, "
              "matching, verification, the solve), like the peers'; the camera clock offset, "
              "estimated from the frames and the UKF before it, is in the notes. PSNR: feather "
              "panoramas at the frames' own resolution (the width in the notes; "
              "[rendering.md](rendering.md#resolution)) against the world after removing the "
              "one global rotation (rendered on %s). Errors as that command reports them. Its "
              "prior row is the UKF alone." % (
                  refine.get("threads", "?"), "" if refine.get("threads") == 1 else "s",
                  refine.get("renderer", "?"))]
        ours = {r["name"]: r for r in refine["results"]}
    L += ["", "| frame set | tool | time | frames registered | mean error | max error | notes |",
          "| --- | --- | --- | --- | --- | --- | --- |"]
    names = [n for n, _ in REG_SETS] + [n for n in ours if n not in labels]
    for name in names:
        label = labels.get(name, name)
        r = ours.get(name)
        if r:
            e, st = r["error_deg"], r.get("stages_s", {})
            L.append("| %s | ukfpano prior (UKF, IMU only) | - | %d / %d | %.3f deg | %.3f deg | "
                     "no images |" % (label, r["frames"], r["frames"], e["prior_mean"],
                                      e["prior_max"]))
            notes = ["%s %.2f s" % (k.replace("_", " "), st[k])
                     for k in ("pairs", "detect", "match", "verify", "solve", "time_offset")
                     if k in st]
            if "pairs_verified" in r:
                notes.append("%d of %d pairs verified" % (r["pairs_verified"], r["pairs_tried"]))
            if "psnr_db" in r:
                p = r["psnr_db"]
                size = ("at %dx%d " % (p["width"], p["height"])) if "width" in p else ""
                notes.append("PSNR %s%.1f -> %.1f dB (Vicon rotations %.1f dB)" % (
                    size, p["prior"], p["refined"], p["truth"]))
            L.append("| %s | ukfpano bench refine (IMU prior + images) | %.2f s | %d / %d | "
                     "%.3f deg | %.3f deg | %s |" % (label, r.get("refine_s", r["total_s"]), r["frames_registered"],
                                                    r["frames"], e["mean"], e["max"],
                                                    "; ".join(notes)))
        for p in (p for p in reg if p["set"] == name):
            if "status" in p:
                L.append("| %s | %s | %s | - of %d | - | - | |" % (label, p["tool"], p["status"],
                                                                 p["frames"]))
            else:
                L.append("| %s | %s | %.1f s | %d / %d | %.3f deg | %.3f deg | %s |" % (
                    label, p["tool"], p["seconds"], p["registered"], p["frames"], p["mean_deg"],
                    p["max_deg"], p["note"]))
    return L


def portable_path(path):
    """A path as a committed doc may show it: relative to the repository root when it lies
    inside the repository or in a folder beside it (../shared/data), else `<work>/NAME`, since
    any other absolute path (a temporary folder, a home directory) names one machine."""
    path = os.path.normpath(os.path.abspath(path))
    rel = os.path.relpath(path, REPO)
    parts = rel.split(os.sep)
    if parts[0] != ".." or (len(parts) > 1 and parts[1] != ".."):
        return rel
    return "<work>/" + os.path.basename(path)


def portable_command(argv):
    """argv for the generated doc: paths rewritten by portable_path, quoted for a shell."""
    out = []
    for i, a in enumerate(argv):
        opt, eq, value = a.partition("=")
        if i == 0 or (i > 0 and argv[i - 1] in PATH_OPTIONS) or a.startswith("/"):
            a = portable_path(a)
        elif eq and opt in PATH_OPTIONS:
            a = opt + "=" + portable_path(value)
        out.append(a)
    return shlex.join(out)


def markdown(est, ren, args, estimate=None, render=None, reg=None, refine=None):
    L = ["# Benchmarks", "",
         "Generated by `bench/peers/run.sh` on %s (%s, %d CPUs, %s). Commands: `%s`." % (
             datetime.date.today().isoformat(), platform.processor() or platform.machine(),
             os.cpu_count(), platform.platform(), portable_command(sys.argv)), "",
         "## Orientation against Vicon (ESE650 sets 1-9)", "",
         "Every tool gets the same calibrated IMU stream (`ukfpano export-imu`, datasheet or "
         "learned calibration), each peer's gain is tuned by grid search on sets 1-9, and every "
         "estimate is scored by `ukfpano evaluate` (heading aligned once per set, Vicon lag "
         "estimated from the IMU, Vicon faults masked). ukfpano runs its shipped parameters "
         "(tuned on sets 1-9, like the peers' gains); its leave-one-out figure, with calibration "
         "and Q/R learned without the set, is in docs/filter.md. Speed: samples/s of "
         "each tool's own loop in this process (Python for the peers, `bench estimate` for "
         "ukfpano). The CSV streams carry the recordings' stuck-gyro faults (sets 1, 2, 4, 5, 8, "
         "9), undetected by the peers; ukfpano finds them in the CSV too (each channel's "
         "quantisation step inferred from the stream, docs/filter.md), and its row on the raw "
         "`.mat` files, with the detection on counts, is listed for comparison.", "",
         "| tool | calibration | tuned | mean geodesic error | worst set | samples/s |",
         "| --- | --- | --- | --- | --- | --- |"]
    for r in sorted(est, key=lambda r: (r["calibration"], r["mean_deg"])):
        L.append("| %s | %s | %s %s | %.2f deg | %.2f deg (set %d) | %s |" % (
            r["peer"], r["calibration"], r["param"], r["value"], r["mean_deg"], r["worst_deg"],
            r["worst_set"], "%.0f" % r["samples_per_s"] if r["samples_per_s"] else "-"))
    conj = [r["peer"] for r in est if r["conjugated"]]
    if conj:
        L += ["", "Quaternions of %s are the conjugate of ukfpano's body-to-world convention "
              "and were conjugated (chosen by the better score on set 1)." % ", ".join(sorted(set(conj)))]
    L += ["", "## Stitching the shared fixture (34 frames, 2048x1024)", "",
          "Same frames (`cam8_jordan_pond_1hz.mat`), same rotations (Vicon set 8 at ts - 0.120 s), "
          "same output size; PSNR over covered pixels against the world photo resized by area "
          "averaging.", "", "| tool | time | what is timed | PSNR |", "| --- | --- | --- | --- |"]
    for r in ren:
        extra = (" (%.2f dB against the world shifted to its half-pixel convention)" %
                 r["psnr_half_pixel_db"]) if "psnr_half_pixel_db" in r else ""
        L.append("| %s | %.2f s | %s | %.2f dB%s |" % (r["tool"], r["seconds"], r["what"],
                                                    r["psnr_db"], extra))
    L += ["", "Time ratios from this run: OpenCV / ukfpano %.2f, nona / ukfpano %s (ukfpano's "
          "figure is a whole process including file I/O; OpenCV's is the in-process warp and "
          "blend only). For throughput at scale see `ukfpano bench render`: %s" % (
              ren[1]["seconds"] / ren[0]["seconds"],
              "%.2f" % (ren[2]["seconds"] / ren[0]["seconds"]) if len(ren) > 2 else "-",
              args.render_summary)]
    if reg:
        L += registration_tables(reg, refine)
    if estimate and render:
        L += bench_tables(estimate, render)
    return "\n".join(L) + "\n"


# Sections measured by hand (their commands stated in them) that a regeneration carries over
# from the previous file, so that each figure stays in this one document.
KEPT_SECTIONS = ["## Stitching at scale", "## Streaming: the whole job and peak memory"]


def kept_sections(path):
    if not os.path.exists(path):
        return ""
    with open(path) as f:
        text = f.read()
    out = ""
    for title in KEPT_SECTIONS:
        at = text.find(title)
        if at < 0:
            continue
        end = text.find("\n## ", at + len(title))
        out += "\n" + text[at:end if end >= 0 else len(text)].rstrip("\n") + "\n"
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ukfpano", required=True)
    ap.add_argument("--data", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--quick", action="store_true", help="one gain per peer (smoke run)")
    ap.add_argument("--render-summary", default="", help="headline of ukfpano bench render")
    ap.add_argument("--from-results", action="store_true",
                    help="reuse WORK/results.json instead of running the peers again")
    ap.add_argument("--bench-estimate-json", help="output of `ukfpano bench estimate --json`")
    ap.add_argument("--bench-render-json", help="output of `ukfpano bench render --matrix --json`")
    ap.add_argument("--bench-refine-json",
                    help="output of `ukfpano bench refine --json` (without it the registration "
                         "table lists the peers only)")
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    log = lambda s: print(s, file=sys.stderr, flush=True)
    scorer = Scorer(args.ukfpano, args.data, args.work)
    results = os.path.join(args.work, "results.json")
    if args.from_results:
        with open(results) as f:
            saved = json.load(f)
        est, ren, reg = saved["estimation"], saved["rendering"], saved.get("registration")
        if reg is None:  # results.json of a run before the registration peers
            log("registration peers (not in %s)" % results)
            saved["registration"] = reg = registration(args, log)
            with open(results, "w") as f:
                json.dump(saved, f, indent=2)
    else:
        log("rendering peers")
        ren = rendering(args, log)
        log("registration peers")
        reg = registration(args, log)
        log("estimation peers")
        est = estimation(args, scorer, log)
        with open(results, "w") as f:
            json.dump({"estimation": est, "rendering": ren, "registration": reg}, f, indent=2)

    def bench(path, cmd, saved_name):
        """The JSON of a bench command: from `path`, else run (and kept in WORK for reruns)."""
        if path:
            with open(path) as f:
                return json.load(f)
        log("running: " + " ".join(cmd))
        out = run(cmd).stdout
        with open(os.path.join(args.work, saved_name), "w") as f:
            f.write(out)
        return json.loads(out)

    estimate = bench(args.bench_estimate_json,
                     [args.ukfpano, "bench", "estimate", "--json", "--ese650",
                      os.path.join(args.data, "ese650")], "estimate.json")
    render = bench(args.bench_render_json, [args.ukfpano, "bench", "render", "--matrix", "--json"],
                   "matrix.json")
    refine = None
    if args.bench_refine_json:
        with open(args.bench_refine_json) as f:
            refine = json.load(f)
    md = markdown(est, ren, args, estimate, render, reg, refine)
    kept = kept_sections(args.out)
    with open(args.out, "w") as f:
        f.write(md.rstrip("\n") + "\n" + kept if kept else md)
    log("wrote %s" % args.out)


if __name__ == "__main__":
    main()
