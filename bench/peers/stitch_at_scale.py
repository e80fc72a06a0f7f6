#!/usr/bin/env python3
"""Stitching at scale, side by side on the same frames and rotations: `ukfpano render` (the
whole process), OpenCV's spherical warper + feather blender (in-process, frames loaded
beforehand, OpenCV's own threads) and Hugin's nona (the whole process), K frames into a
W x H equirectangular panorama; prints a markdown section for docs/benchmarks.md.

The frames: `ukfpano synth` of Vicon set 1 in the Jordan Pond world at --rate (18 Hz: about
1000 frames of 320 x 240), stamped on the Vicon clock, so every tool gets Vicon's rotations at
ts. PSNR over each tool's covered pixels against the world photo resized by area averaging
(OpenCV also against the world half a pixel over, its pixel-centre convention).

    bench/peers/.venv/bin/python bench/peers/stitch_at_scale.py --ukfpano build/apps/ukfpano \\
        --data ../shared/data --work build/peers/scale
"""
import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import peers  # noqa: E402  (the same stitchers and PSNR as the fixture table)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ukfpano", required=True)
    ap.add_argument("--data", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--rate", type=float, default=18.0, help="synth frame rate (Hz)")
    ap.add_argument("--width", type=int, default=4096)
    ap.add_argument("--threads", type=int, default=2, help="OpenCV threads")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs of ukfpano and OpenCV")
    ap.add_argument("--no-nona", action="store_true")
    args = ap.parse_args()
    import cv2
    cv2.setNumThreads(args.threads)
    os.makedirs(args.work, exist_ok=True)
    log = lambda s: print(s, file=sys.stderr, flush=True)
    W, H = args.width, args.width // 2
    vicon = os.path.join(args.data, "ese650/vicon/viconRot1.mat")
    world_path = os.path.join(args.data, "worlds/jordan_pond_4096x2048.jpg")
    cam = os.path.join(args.work, "cam1_%ghz.mat" % args.rate)
    if not os.path.exists(cam):
        log("synth: %s" % cam)
        peers.run([args.ukfpano, "synth", "--vicon", vicon, "--world", world_path,
                   "--rate", str(args.rate), "--out", cam])
    frames, R = peers.camera_frames(args.data, cam, 0.0, vicon)
    world = cv2.resize(cv2.imread(world_path), (W, H), interpolation=cv2.INTER_AREA)
    shifted = cv2.warpAffine(world, np.float32([[1, 0, 0.5], [0, 1, 0.5]]), (W, H),
                             flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
    rows = []

    out = os.path.join(args.work, "ukfpano.png")
    # No exposure compensation: the peers do none either (and these frames need none).
    cmd = [args.ukfpano, "render", "--cam", cam, "--vicon", vicon, "--time-offset", "0",
           "--width", str(W), "--exposure", "off", "--out", out]
    subprocess.run(cmd, check=True, capture_output=True)  # warm-up: file cache, shader cache
    secs = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        secs.append(time.perf_counter() - t0)
    img = cv2.imread(out, cv2.IMREAD_UNCHANGED)
    rows.append(("ukfpano render (Vulkan, lavapipe)", secs,
                 "whole process: read, prefilter, render, write PNG",
                 peers.psnr(img[:, :, :3], img[:, :, 3] > 0, world), None))
    log("ukfpano: %s s" % ", ".join("%.2f" % s for s in secs))

    secs = []
    for _ in range(args.repeats):
        img, cov, s = peers.opencv_stitch(frames, R, W, H)
        secs.append(s)
        log("OpenCV: %.2f s" % s)
    rows.append(("OpenCV spherical warper + feather blender, %d threads" % args.threads, secs,
                 "in-process warp + blend only (frames loaded)", peers.psnr(img, cov, world),
                 peers.psnr(img, cov, shifted)))

    if not args.no_nona:
        try:
            img, cov, s = peers.hugin_stitch(frames, R, args.work, W, H)
            rows.append(("Hugin nona", [s], "whole process (TIFF, no seam blending)",
                         peers.psnr(img, cov, world), None))
            log("nona: %.2f s" % s)
        except (subprocess.CalledProcessError, FileNotFoundError) as e:
            log("nona failed: %s" % e)

    med = [statistics.median(r[1]) for r in rows]
    print("| tool | time, median (min-max) | what is timed | PSNR |")
    print("| --- | --- | --- | --- |")
    for r, m in zip(rows, med):
        half = " (%.2f dB half a pixel over)" % r[4] if r[4] is not None else ""
        spread = " (%.2f-%.2f)" % (min(r[1]), max(r[1])) if len(r[1]) > 1 else ""
        print("| %s | %.2f s%s | %s | %.2f dB%s |" % (r[0], m, spread, r[2], r[3], half))
    print()
    print("%d frames of %dx%d into %dx%d; OpenCV / ukfpano %.1fx%s." % (
        len(frames), frames[0].shape[1], frames[0].shape[0], W, H, med[1] / med[0],
        ", nona / ukfpano %.1fx" % (med[2] / med[0]) if len(med) > 2 else ""))


if __name__ == "__main__":
    main()
