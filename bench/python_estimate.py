"""estimate() from Python against `ukfpano bench estimate`, on the same 10^6 samples, in one run.

    .venv/bin/python bench/python_estimate.py [--cli build/apps/ukfpano] [--repeats 3]

The input: ESE650 imuRaw1 in physical units (`ukfpano export-imu`), repeated end to end to
10^6 samples with its times continued, written as one CSV. `bench estimate --imu CSV` times
runFilter on it (io::loadPreparedImu: prepareCalibratedImu, the shipped parameters, which
have no bias state: variants ukf_3d and ukf_3d_rts, filter and smoother); Python times, on
the same samples (load_imu_csv), run_filter (the same runFilter on the prepared recording,
numpy out: what the bench times) and the whole estimate() call (numpy in, the preparation of
prepare_imu, which the bench does not time, then run_filter). Each the median of `repeats`
runs after a warm-up, one thread. Figures: docs/python.md#speed.
"""

import argparse
import json
import os
import pathlib
import subprocess
import tempfile
import time

import numpy as np

import ukfpano

SAMPLES = 1_000_000


def write_tiled_recording(cli, imu, out, n):
    """imu (an ESE650 .mat) in physical units, repeated to n samples, as the CSV export-imu writes."""
    once = out.with_name("once.csv")
    subprocess.run([cli, "export-imu", "--imu", imu, "--out", once], check=True, capture_output=True)
    rows = np.loadtxt(once, delimiter=",", skiprows=1)
    reps = -(-n // len(rows))
    dt = np.diff(rows[:, 0])
    steps = np.tile(np.append(dt, np.median(dt)), reps)[: n - 1]
    tiled = np.tile(rows, (reps, 1))[:n]
    tiled[:, 0] = rows[0, 0] + np.concatenate([[0.0], np.cumsum(steps)])
    fmt = ["%.6f"] + ["%.9g"] * 6
    np.savetxt(out, tiled, fmt=fmt, delimiter=",", header="t,gx,gy,gz,ax,ay,az", comments="")


def median_rate(call, n, repeats):
    """(median samples per wall second, median samples per CPU second of this thread): the
    calls release the GIL but run on this thread, so its CPU time is theirs, and it is what
    the bench's samples_per_cpu_s reads too (robust on a machine shared with other work)."""
    call()  # warm-up
    wall, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.thread_time()
        call()
        wall.append(n / (time.perf_counter() - start))
        cpu.append(n / (time.thread_time() - start_cpu))
    return float(np.median(wall)), float(np.median(cpu))


def main():
    repo = pathlib.Path(__file__).resolve().parents[1]
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cli", default=str(repo / "build" / "apps" / "ukfpano"))
    parser.add_argument("--data", default=os.environ.get("UKFPANO_DATA", str(repo.parent / "shared" / "data")))
    parser.add_argument("--repeats", type=int, default=3)
    a = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        csv = pathlib.Path(tmp) / "imu.csv"
        write_tiled_recording(a.cli, pathlib.Path(a.data) / "ese650" / "imu" / "imuRaw1.mat", csv, SAMPLES)
        bench = subprocess.run(
            [a.cli, "bench", "estimate", "--json", "--imu", csv, "--samples", "1000", "--smooth-samples", "1000",
             "--repeats", str(a.repeats)],
            check=True, capture_output=True, text=True,
        )
        log = ukfpano.load_imu_csv(csv)
    rows = {r["variant"]: r for r in json.loads(bench.stdout)["results"] if r["workload"] == "file imu.csv"}
    assert len(log.t) == SAMPLES == rows["ukf_3d"]["samples"]
    imu = ukfpano.prepare_imu(log.t, log.gyro, log.accel)
    prepare = median_rate(lambda: ukfpano.prepare_imu(log.t, log.gyro, log.accel), SAMPLES, a.repeats)
    print(f"prepare_imu alone: {prepare[0]:.0f} samples/s, {prepare[1]:.0f} per CPU s (the bench does not time it)")
    for smooth, variant in ((False, "ukf_3d"), (True, "ukf_3d_rts")):
        cli = rows[variant]["samples_per_s_median"], rows[variant]["samples_per_cpu_s_median"]
        run = median_rate(lambda: ukfpano.run_filter(imu, smooth=smooth), SAMPLES, a.repeats)
        whole = median_rate(lambda: ukfpano.estimate(log.t, log.gyro, log.accel, smooth=smooth), SAMPLES, a.repeats)
        for k, clock in enumerate(("wall", "CPU")):
            print(f"{variant:10s} per {clock:4s} s: bench {cli[k]:7.0f}  run_filter(smooth={smooth!s:5s}) {run[k]:7.0f}"
                  f" ({run[k] / cli[k]:.3f} of bench)  estimate() {whole[k]:7.0f} ({whole[k] / cli[k]:.3f} of bench)")

if __name__ == "__main__":
    main()
