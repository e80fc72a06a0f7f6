"""estimate() from Python against `ukfpano bench estimate`, on the same 10^6 samples, in one run.

    .venv/bin/python bench/python_estimate.py [--cli build/apps/ukfpano] [--rounds 5]

The input: ESE650 imuRaw1 in physical units (`ukfpano export-imu`), repeated end to end to
10^6 samples with its times continued, written as one CSV. `bench estimate --imu CSV` times
runFilter on it (io::loadPreparedImu: prepareCalibratedImu, the shipped parameters, which
have no bias state: variants ukf_3d and ukf_3d_rts, filter and smoother); Python times, on
the same samples (load_imu_csv), run_filter (the same runFilter on the prepared recording,
numpy out: what the bench's variants time) and the whole estimate() call (numpy in, the
preparation of prepare_imu, then run_filter), which compares with the bench's "prepare" row
plus its variant: the path of `ukfpano estimate` after reading the file. One thread. On a
machine shared with other work the rates drift from minute to minute, so the two sides
alternate: `rounds` times one bench run (one timed run after its warm-up), then one timed
Python run of each call after its warm-up; each figure is the median over the rounds.
Figures: docs/python.md#speed.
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


def rates(call, n):
    """(samples per wall second, samples per CPU second of this thread) of one call after a
    warm-up: the calls release the GIL but run on this thread, so its CPU time is theirs, and
    it is what the bench's samples_per_cpu_s reads too."""
    call()  # warm-up
    start, start_cpu = time.perf_counter(), time.thread_time()
    call()
    return n / (time.perf_counter() - start), n / (time.thread_time() - start_cpu)


def main():
    repo = pathlib.Path(__file__).resolve().parents[1]
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cli", default=str(repo / "build" / "apps" / "ukfpano"))
    parser.add_argument("--data", default=os.environ.get("UKFPANO_DATA", str(repo.parent / "shared" / "data")))
    parser.add_argument("--rounds", type=int, default=5)
    a = parser.parse_args()

    variants = ((False, "ukf_3d"), (True, "ukf_3d_rts"))
    figures = {}  # (name, variant) -> [(wall, cpu) per round]
    with tempfile.TemporaryDirectory() as tmp:
        csv = pathlib.Path(tmp) / "imu.csv"
        write_tiled_recording(a.cli, pathlib.Path(a.data) / "ese650" / "imu" / "imuRaw1.mat", csv, SAMPLES)
        log = ukfpano.load_imu_csv(csv)
        imu = ukfpano.prepare_imu(log.t, log.gyro, log.accel)
        assert len(log.t) == SAMPLES
        for _ in range(a.rounds):
            bench = subprocess.run(
                [a.cli, "bench", "estimate", "--json", "--imu", csv, "--samples", "1000", "--smooth-samples", "1000",
                 "--repeats", "1"],
                check=True, capture_output=True, text=True,
            )
            for r in json.loads(bench.stdout)["results"]:
                if r["workload"] == "file imu.csv":
                    figures.setdefault(("bench", r["variant"]), []).append(
                        (r["samples_per_s_median"], r["samples_per_cpu_s_median"]))
            figures.setdefault(("prepare_imu", ""), []).append(
                rates(lambda: ukfpano.prepare_imu(log.t, log.gyro, log.accel), SAMPLES))
            for smooth, variant in variants:
                figures.setdefault(("run_filter", variant), []).append(
                    rates(lambda: ukfpano.run_filter(imu, smooth=smooth), SAMPLES))
                figures.setdefault(("estimate", variant), []).append(
                    rates(lambda: ukfpano.estimate(log.t, log.gyro, log.accel, smooth=smooth), SAMPLES))
    med = {key: np.median(np.array(v), axis=0) for key, v in figures.items()}
    print(f"10^6 samples, median of {a.rounds} rounds; samples/s per wall s and per CPU s of the thread")
    bp, pp = med[("bench", "prepare")], med[("prepare_imu", "")]
    for k, clock in enumerate(("wall", "CPU")):
        print(f"preparation   per {clock:4s} s: bench {bp[k]:8.0f}  prepare_imu {pp[k]:8.0f} ({pp[k] / bp[k]:.3f} of bench)")
    for smooth, variant in variants:
        b, r, e = med[("bench", variant)], med[("run_filter", variant)], med[("estimate", variant)]
        for k, clock in enumerate(("wall", "CPU")):
            # The CLI's estimate path after reading: the bench's preparation, then its filter.
            path = 1.0 / (1.0 / bp[k] + 1.0 / b[k])
            print(f"{variant:10s}  per {clock:4s} s: bench {b[k]:8.0f}  run_filter {r[k]:8.0f} ({r[k] / b[k]:.3f} of bench)"
                  f"  | bench prepare+filter {path:8.0f}  estimate() {e[k]:8.0f} ({e[k] / path:.3f} of it,"
                  f" {e[k] / b[k]:.3f} of the filter alone)")


if __name__ == "__main__":
    main()
