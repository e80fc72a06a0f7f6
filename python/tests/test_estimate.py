"""estimate and OrientationFilter: the same numbers as `ukfpano estimate`, and clear refusals."""

import json

import numpy as np
import pytest

import ukfpano

#: The ESE650 sets compared with the CLI: a short one with Vicon faults (1) and one with a
#: stuck gyro channel (the sets the C++ fault tests use: 2, 8).
ESE650_SETS = [1, 8]


def rotation_csv_lines(t, q):
    """The lines io::writeRotationCsv writes (t %.6f, q %.9f): the CLI's precision."""
    return ["%.6f,%.9f,%.9f,%.9f,%.9f" % (ti, *qi) for ti, qi in zip(t, q)]


def cli_estimate(cli, tmp_path, imu, *extra):
    out = tmp_path / "estimate.csv"
    r = cli("estimate", "--imu", imu, "--out", out, *extra)
    assert r.returncode == 0, r.stderr
    return out.read_text().splitlines()[1:]


@pytest.mark.dataset
@pytest.mark.parametrize("smooth", [True, False])
@pytest.mark.parametrize("number", ESE650_SETS)
def test_ese650_equals_cli(cli, dataset, tmp_path, number, smooth):
    imu = dataset(f"ese650/imu/imuRaw{number}.mat")
    expected = cli_estimate(cli, tmp_path, imu, "--smooth", "on" if smooth else "off")
    raw = ukfpano.load_ese650_imu(imu)
    q, cov = ukfpano.estimate(raw.t, raw.gyro, raw.accel, calibration=ukfpano.Calibration.shipped(), smooth=smooth)
    assert rotation_csv_lines(raw.t, q) == expected
    assert cov.shape == (len(raw.t), 3, 3)
    assert np.all(np.linalg.eigvalsh(cov) > 0)


@pytest.mark.dataset
def test_physical_units_csv_equals_cli(cli, dataset, tmp_path):
    """A log in physical units (export-imu's CSV) through prepareCalibratedImu, as --imu x.csv."""
    csv = tmp_path / "imu.csv"
    r = cli("export-imu", "--imu", dataset("ese650/imu/imuRaw3.mat"), "--out", csv)
    assert r.returncode == 0, r.stderr
    expected = cli_estimate(cli, tmp_path, csv)
    log = ukfpano.load_imu_csv(csv)
    q, _ = ukfpano.estimate(log.t, log.gyro, log.accel)
    assert rotation_csv_lines(log.t, q) == expected
    # load_imu detects the format as --imu does.
    assert all(np.array_equal(a, b) for a, b in zip(ukfpano.load_imu(csv), log))


@pytest.mark.dataset
def test_params_and_calibration_files(cli, dataset, tmp_path):
    """params and calibration given as JSON paths read as the CLI's --params and --calib."""
    imu = dataset("ese650/imu/imuRaw1.mat")
    params = tmp_path / "params.json"
    values = ukfpano.FilterParams(gyro_noise=0.02, bias_state=True).to_dict()
    params.write_text(json.dumps(values))
    expected = cli_estimate(cli, tmp_path, imu, "--params", params, "--mode", "predict")
    raw = ukfpano.load_ese650_imu(imu)
    q, _ = ukfpano.estimate(*raw, calibration=ukfpano.Calibration.shipped(), params=str(params), mode="predict")
    assert rotation_csv_lines(raw.t, q) == expected
    loaded = ukfpano.FilterParams.from_json(params)
    assert loaded.bias_state and loaded.gyro_noise == 0.02


#: The filter integrates each sample's rate over the interval before or after it: up to one
#: sample's turn (0.6 rad/s x 10 ms = 6e-3 rad) from the integral, plus the noise's random
#: walk (1e-3 rad/s over 4 s: about 2e-5 rad).
YAW_TOLERANCE_RAD = 1e-2


def test_covariance_is_a_view_of_the_result():
    """The covariances leave C++ without a copy (a strided view of the Mat3 vector)."""
    n = 500
    t = np.arange(n) * 0.01
    rng = np.random.default_rng(4)
    gyro = rng.normal(scale=1e-3, size=(n, 3))  # noise: a constant channel reads as stuck
    # A static second (the bias is measured there), then a turn about body z.
    moving = t >= 1.0
    gyro[moving, 2] += 0.5 + 0.1 * np.sin(2 * np.pi * t[moving])
    accel = np.tile([0.0, 0.0, 1.0], (n, 1)) + rng.normal(scale=1e-3, size=(n, 3))
    q, cov = ukfpano.estimate(t, gyro, accel, smooth=False)
    assert not cov.flags["OWNDATA"] and cov.base is not None
    assert np.allclose(cov, np.transpose(cov, (0, 2, 1)))
    # Turning about body z, which stays up: the yaw is the integral of the rate.
    yaw = np.unwrap(ukfpano.roll_pitch_yaw(q)[:, 2])
    tm = np.clip(t - 1.0, 0.0, None)
    expected = 0.5 * tm + 0.1 * (1 - np.cos(2 * np.pi * tm)) / (2 * np.pi)
    assert np.abs(yaw - expected).max() < YAW_TOLERANCE_RAD


def test_orientation_filter_per_sample():
    f = ukfpano.OrientationFilter(ukfpano.FilterParams(bias_state=True))
    first = f.update(0.0, np.zeros(3), np.array([0.0, 0.0, 1.0]))
    assert first.step == "initialised" and f.initialized
    assert np.allclose(first.q_world_body, [1, 0, 0, 0])
    e = f.update(0.01, np.array([0.0, 0.0, 0.1]), np.array([0.0, 0.0, 1.0]))
    assert e.step == "updated" and e.t == 0.01
    assert e.gyro_bias_rad_s.shape == (3,) and e.attitude_covariance.shape == (3, 3)
    # Hard cases: a NaN sample and a time going backwards change nothing.
    before = f.estimate.q_world_body
    assert f.update(0.02, np.array([np.nan, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])).step == "skipped"
    assert f.update(0.005, np.zeros(3), np.array([0.0, 0.0, 1.0])).step == "skipped"
    assert f.skipped == 2 and np.array_equal(f.estimate.q_world_body, before)
    # Free fall: gyro only.
    assert f.update(0.03, np.zeros(3), np.zeros(3)).step == "predicted" and f.rejected == 1


def test_orientation_filter_initialize():
    f = ukfpano.OrientationFilter(mode="predict")
    q0 = np.array([np.cos(0.25), 0.0, 0.0, np.sin(0.25)])  # 0.5 rad about z
    f.initialize(1.0, q0)
    e = f.update(1.1, np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, 1.0]))
    assert ukfpano.roll_pitch_yaw(e.q_world_body[None])[0, 2] == pytest.approx(0.6, abs=1e-9)


N = 10


@pytest.mark.parametrize(
    "args, error, message",
    [
        ((np.arange(N, dtype=np.float32), np.zeros((N, 3)), np.zeros((N, 3))), TypeError, "t: expected a float64"),
        ((np.arange(N) * 1.0, np.zeros((N, 2)), np.zeros((N, 3))), ValueError, r"gyro: expected shape \(N, 3\)"),
        ((np.arange(N) * 1.0, np.zeros((N, 3)), np.zeros((N - 1, 3))), ValueError, "accel: has 9 rows, but t has 10"),
        ((np.arange(N) * 1.0, np.zeros((N, 3), np.int64), np.zeros((N, 3))), TypeError, "gyro: expected a float64"),
        ((np.zeros(N), np.zeros((N, 3)), np.zeros((N, 3))), ValueError, r"t: times must increase strictly \(row 1\)"),
        ((np.zeros(1), np.zeros((1, 3)), np.zeros((1, 3))), ValueError, "t: needs at least 2 samples"),
    ],
)
def test_estimate_refuses_bad_arrays(args, error, message):
    with pytest.raises(error, match=message):
        ukfpano.estimate(*args)


def test_bad_options():
    t, g, a = np.arange(3.0), np.zeros((3, 3)), np.tile([0.0, 0.0, 1.0], (3, 1))
    with pytest.raises(ValueError, match="mode: must be 'ukf' or 'predict'"):
        ukfpano.estimate(t, g, a, mode="kalman")
    with pytest.raises(TypeError, match="no parameter 'gyro_nosie'"):
        ukfpano.FilterParams(gyro_nosie=1.0)
    with pytest.raises(ValueError, match="gyro_noise: must be positive"):
        ukfpano.FilterParams(gyro_noise=-1.0)
    with pytest.raises(TypeError, match=r"gyro: expected a float64 array of shape \(3,\)"):
        ukfpano.OrientationFilter().update(0.0, [0, 0, 0], np.zeros(3))
