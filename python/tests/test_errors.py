"""Bad input raises the CLI's error, with the CLI's one-line message."""

import pytest

import ukfpano


def cli_error(result):
    """The CLI's message: its one line "ukfpano: error: MESSAGE" on stderr, exit 2."""
    assert result.returncode == 2, result.stderr
    lines = [l for l in result.stderr.splitlines() if l.startswith("ukfpano: error: ")]
    assert len(lines) == 1, result.stderr
    return lines[0][len("ukfpano: error: ") :]


def test_missing_file_raises_input_error(tmp_path):
    missing = tmp_path / "imuRaw99.mat"
    with pytest.raises(ukfpano.InputError) as e:
        ukfpano.load_ese650_imu(missing)
    assert isinstance(e.value, ValueError)
    assert str(e.value).startswith(str(missing) + ": ")


@pytest.mark.dataset
def test_truncated_mat_same_message_as_cli(cli, dataset, tmp_path):
    whole = dataset("ese650/imu/imuRaw1.mat").read_bytes()
    truncated = tmp_path / "imuRaw1.mat"
    truncated.write_bytes(whole[: len(whole) // 2])
    expected = cli_error(cli("estimate", "--imu", truncated, "--out", tmp_path / "q.csv"))
    with pytest.raises(ukfpano.InputError) as e:
        ukfpano.load_ese650_imu(truncated)
    assert str(e.value) == expected
    vicon = tmp_path / "viconRot1.mat"
    vicon.write_bytes(dataset("ese650/vicon/viconRot1.mat").read_bytes()[:300])
    imu = dataset("ese650/imu/imuRaw1.mat")
    expected = cli_error(cli("estimate", "--imu", imu, "--vicon", vicon, "--out", tmp_path / "q.csv"))
    with pytest.raises(ukfpano.InputError) as e:
        ukfpano.load_vicon(vicon)
    assert str(e.value) == expected


@pytest.mark.parametrize(
    "name, content",
    [
        ("backwards.csv", "t,gx,gy,gz,ax,ay,az\n0.0,0,0,0,0,0,9.8\n0.02,0,0,0,0,0,9.8\n0.01,0,0,0,0,0,9.8\n"),
        ("short_row.csv", "t,gx,gy,gz,ax,ay,az\n0.0,0,0,0,0,0,9.8\n0.01,0,0\n"),
        ("nan.csv", "t,gx,gy,gz,ax,ay,az\n0.0,0,0,0,0,0,9.8\n0.01,nan,0,0,0,0,9.8\n"),
        ("unknown.txt", "hello\n"),
    ],
)
def test_bad_imu_log_same_message_as_cli(cli, tmp_path, name, content):
    path = tmp_path / name
    path.write_text(content)
    expected = cli_error(cli("estimate", "--imu", path, "--out", tmp_path / "q.csv"))
    with pytest.raises(ukfpano.InputError) as e:
        ukfpano.load_imu(path)
    assert str(e.value) == expected


def test_bad_json_same_message_as_cli(cli, tmp_path):
    params = tmp_path / "params.json"
    params.write_text('{"gyro_noise": -1}\n')
    imu = tmp_path / "imu.csv"
    imu.write_text("t,gx,gy,gz,ax,ay,az\n0.0,0,0,0,0,0,9.8\n0.01,0,0,0,0,0,9.8\n")
    expected = cli_error(cli("estimate", "--imu", imu, "--params", params, "--out", tmp_path / "q.csv"))
    with pytest.raises(ukfpano.InputError) as e:
        ukfpano.FilterParams.from_json(params)
    assert str(e.value) == expected
    with pytest.raises(ukfpano.InputError) as e:
        ukfpano.estimate(*ukfpano.load_imu(imu), params=params)
    assert str(e.value) == expected
