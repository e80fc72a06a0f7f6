"""align (clock offset) and refine (image registration) on the fixture, against the CLI."""

import json

import numpy as np
import pytest

import ukfpano

#: The fixture was stamped ts = t_capture + 0.120 s (shared/data/README.md).
FIXTURE_OFFSET_S = 0.120
#: What the CLI's tests accept for an offset estimate of the fixture (one 100 Hz Vicon step / 4).
OFFSET_TOLERANCE_S = 2.5e-3
#: Offsets searched, s either side of 0: wide enough to hold the fixture's, narrow to keep the
#: two runs (CLI and Python) short.
SEARCH_S = 0.3


@pytest.fixture(scope="module")
def fixture(dataset):
    cam = dataset("synthetic/cam8_jordan_pond_1hz.mat")
    vicon = dataset("ese650/vicon/viconRot8.mat")
    return cam, vicon, ukfpano.load_camera(cam), ukfpano.load_vicon(vicon)


@pytest.mark.dataset
def test_align_equals_cli(cli, fixture):
    cam, vicon_path, (frames, ts), vicon = fixture
    r = cli("align", "--cam", cam, "--vicon", vicon_path, "--json", "--search", SEARCH_S)
    assert r.returncode == 0, r.stderr
    expected = json.loads(r.stdout)
    found = ukfpano.align(frames, ts, vicon.t, vicon.q_world_body, vicon.valid, search_s=SEARCH_S)
    assert found["offset_s"] == pytest.approx(FIXTURE_OFFSET_S, abs=OFFSET_TOLERANCE_S)
    for key in ("offset_s", "uncertainty_s", "confidence", "pairs", "evaluations"):
        assert found[key] == expected[key], key


@pytest.mark.dataset
def test_refine_equals_cli(cli, fixture, tmp_path):
    cam, vicon_path, (frames, ts), vicon = fixture
    out = tmp_path / "refined.csv"
    r = cli("refine", "--cam", cam, "--vicon", vicon_path, "--time-offset", "0.12", "--out", out)
    assert r.returncode == 0, r.stderr
    t, q, report = ukfpano.refine(frames, ts, vicon.t, vicon.q_world_body, vicon.valid, time_offset_s=0.12)
    lines = ["%.6f,%.9f,%.9f,%.9f,%.9f" % (ti, *qi) for ti, qi in zip(t, q)]
    assert lines == out.read_text().splitlines()[1:]
    assert report["frames_linked"] == report["frames"] == len(ts)
    assert report["summary"] in r.stdout + r.stderr


def test_align_refuses_motionless_rotations():
    """Frames of one still rotation say nothing about the clock: refused with the CLI's words."""
    rng = np.random.default_rng(2)
    frames = np.repeat(rng.integers(0, 256, (1, 240, 320, 3), dtype=np.uint8), 12, axis=0)
    ts = np.arange(12) * 0.5
    t = np.arange(-100, 700) * 0.01
    q = np.tile([1.0, 0.0, 0.0, 0.0], (len(t), 1))
    with pytest.raises(ukfpano.AlignmentRefused, match="^cannot estimate the camera time offset: "):
        ukfpano.align(frames, ts, t, q)


def test_align_bad_arrays():
    frames = np.zeros((3, 240, 320, 3), np.uint8)
    t = np.arange(10) * 0.1
    q = np.tile([1.0, 0.0, 0.0, 0.0], (10, 1))
    with pytest.raises(ValueError, match="ts: has 2 rows, but frames has 3"):
        ukfpano.align(frames, np.arange(2.0), t, q)
    with pytest.raises(ValueError, match=r"q_world_body: expected shape \(N, 4\)"):
        ukfpano.align(frames, np.arange(3.0), t, q[:, :3])
    with pytest.raises(ValueError, match="t: times must increase strictly"):
        ukfpano.align(frames, np.arange(3.0), t[::-1].copy(), q)
    with pytest.raises(ValueError, match="q_world_body: row 0 is not a rotation"):
        ukfpano.refine(frames, np.arange(3.0), t, np.zeros((10, 4)))
