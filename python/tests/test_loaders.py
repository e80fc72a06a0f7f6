"""The IMU loaders besides the .mat: each gives what the CLI's --imu reads (checked through
`ukfpano estimate`, whose output pins every sample), and load_imu detects the format."""

import numpy as np
import pytest

import ukfpano

from test_estimate import cli_estimate, rotation_csv_lines

#: Specific force in m/s^2 per g, as the loaders convert (docs/conventions.md).
G0 = 9.80665


def motion(n=1500, rate_hz=200.0, seed=5):
    """A static second, then a wobble, with sensor noise (fixed seed): t s, gyro rad/s, accel g."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate_hz
    gyro = rng.normal(scale=2e-3, size=(n, 3))
    moving = t >= 1.0
    gyro[moving] += 0.6 * np.sin(np.outer(t[moving], [3.0, 2.0, 1.3]))
    accel = np.tile([0.0, 0.0, 1.0], (n, 1)) + rng.normal(scale=2e-3, size=(n, 3))
    return t, gyro, accel


def write_euroc(path, t, gyro, accel):
    header = ("#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
              "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]")
    rows = [f"{int(round(1.4e18 + ti * 1e9))},{g[0]:.9g},{g[1]:.9g},{g[2]:.9g},{a[0] * G0:.9g},{a[1] * G0:.9g},{a[2] * G0:.9g}"
            for ti, g, a in zip(t, gyro, accel)]
    path.write_text("\n".join([header, *rows]) + "\n")


def write_gcsv(path, t, gyro, accel):
    """Raw integer rows with the scales of a typical log, camera axes as logged (XYZ)."""
    head = ["GYROFLOW IMU LOG", "version,1.3", "id,ukfpano_test", "orientation,XYZ", "tscale,0.001",
            "gscale,0.0001", "ascale,0.0001", "t,gx,gy,gz,ax,ay,az"]
    rows = [f"{int(round(ti * 1e3))},{','.join(str(int(round(v / 1e-4))) for v in (*g, *a))}"
            for ti, g, a in zip(t, gyro, accel)]
    path.write_text("\n".join(head + rows) + "\n")


@pytest.mark.parametrize("name, write, load", [
    ("imu0_data.csv", write_euroc, ukfpano.load_euroc_imu),
    ("log.gcsv", write_gcsv, ukfpano.load_gcsv),
])
def test_format_estimates_as_the_cli(cli, tmp_path, name, write, load):
    path = tmp_path / name
    write(path, *motion())
    log = load(path)
    assert len(log.t) == 1500 and np.all(np.diff(log.t) > 0)
    assert np.allclose(np.linalg.norm(log.accel[:100], axis=1), 1.0, atol=0.01)  # in g
    detected = ukfpano.load_imu(path)
    assert all(np.array_equal(a, b) for a, b in zip(detected, log))
    q, _ = ukfpano.estimate(*log)
    assert rotation_csv_lines(log.t, q) == cli_estimate(cli, tmp_path, path)


@pytest.mark.dataset
def test_gopro_telemetry_estimates_as_the_cli(cli, dataset, tmp_path):
    mp4 = dataset("real/gopro_karma/karma.mp4")
    log = ukfpano.load_gopro_imu(mp4)
    # The telemetry measured independently (shared/data/README.md): |accel| about 9.80 m/s^2.
    assert np.mean(np.linalg.norm(log.accel, axis=1)) * G0 == pytest.approx(9.80, abs=0.05)
    q, _ = ukfpano.estimate(*log)
    assert rotation_csv_lines(log.t, q) == cli_estimate(cli, tmp_path, mp4)
