"""render: the Vulkan renderer against the CPU reference (as tests/test_render.cpp), the CLI's
image on the same inputs, and clear refusals of bad arrays."""

import numpy as np
import pytest

import ukfpano

#: Fraction of covered pixels where GPU and CPU agree within one level: the bound of
#: tests/test_render.cpp (kMinGpuCpuAgreement), 1e-5 of the covered pixels may differ.
MIN_GPU_CPU_AGREEMENT = 0.99999


def agreement(a, b):
    """Covered in either image -> fraction covered in both with every channel within 1 level."""
    ca, cb = a[..., 3] != 0, b[..., 3] != 0
    covered = ca | cb
    diff = np.abs(a[..., :3].astype(int) - b[..., :3].astype(int)).max(axis=-1)
    within = ca & cb & (diff <= 1)
    return within.sum() / max(covered.sum(), 1)


def rotation(axis, angle):
    """R of `angle` rad about unit `axis` (Rodrigues)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def textured_frames(count, seed):
    """Frames of smooth random texture (fixed seed), 320 x 240 RGB."""
    rng = np.random.default_rng(seed)
    coarse = rng.integers(0, 256, size=(count, 30, 40, 3), dtype=np.uint8)
    return np.repeat(np.repeat(coarse, 8, axis=1), 8, axis=2)


def hard_rotations(count, seed):
    """Frames across the +-180 deg seam and near both poles, the rest random."""
    rng = np.random.default_rng(seed)
    R = [rotation([0, 0, 1], np.pi), rotation([0, 1, 0], -np.pi / 2 + 0.05), rotation([0, 1, 0], np.pi / 2 - 0.05)]
    while len(R) < count:
        R.append(rotation(rng.normal(size=3), rng.uniform(0, np.pi)))
    return np.stack(R[:count])


@pytest.mark.parametrize("projection", ["equirect", "cylindrical"])
@pytest.mark.parametrize("blend", ["feather", "latest"])
@pytest.mark.parametrize("camera", ["pinhole", "equiangular"])
def test_gpu_matches_cpu_reference(has_vulkan, projection, blend, camera):
    if not has_vulkan:
        pytest.skip("no Vulkan device")
    frames, R = textured_frames(9, seed=7), hard_rotations(9, seed=11)
    kwargs = dict(width=512, projection=projection, blend=blend, camera=camera)
    gpu = ukfpano.render(frames, R, device=0, **kwargs)
    cpu = ukfpano.render(frames, R, device="cpu", **kwargs)
    assert gpu.dtype == np.uint8 and gpu.shape == cpu.shape
    assert gpu.shape == ((256, 512, 4) if projection == "equirect" else gpu.shape)
    assert (cpu[..., 3] != 0).mean() > 0.2  # the frames cover a good part of the panorama
    assert agreement(gpu, cpu) >= MIN_GPU_CPU_AGREEMENT


def test_rgb_and_rgba_frames_give_one_image():
    frames, R = textured_frames(3, seed=3), hard_rotations(3, seed=5)
    rgba = np.concatenate([frames, np.full(frames.shape[:3] + (1,), 255, np.uint8)], axis=-1)
    a = ukfpano.render(frames, R, width=128, device="cpu")
    b = ukfpano.render(rgba, R, width=128, device="cpu")
    assert np.array_equal(a, b)


@pytest.mark.dataset
def test_fixture_panorama_equals_cli(cli, dataset, tmp_path):
    """The jordan pond fixture with the Vicon rotations and its 0.120 s offset, CPU reference:
    load_camera, load_vicon, frame_rotations and render give the CLI's image bit for bit."""
    matplotlib = pytest.importorskip("matplotlib.image")
    cam = dataset("synthetic/cam8_jordan_pond_1hz.mat")
    vicon_path = dataset("ese650/vicon/viconRot8.mat")
    out = tmp_path / "pano.png"
    # The bindings' render does no exposure compensation (the CLI's default estimates it).
    r = cli("render", "--cam", cam, "--vicon", vicon_path, "--time-offset", "0.12", "--width", "512",
            "--cpu", "--exposure", "off", "--out", out)
    assert r.returncode == 0, r.stderr
    expected = np.round(matplotlib.imread(out) * 255).astype(np.uint8)
    frames, ts = ukfpano.load_camera(cam)
    vicon = ukfpano.load_vicon(vicon_path)
    index, R = ukfpano.frame_rotations(ts, vicon.t, vicon.q_world_body, vicon.valid, time_offset_s=0.12)
    assert len(index) == len(ts)
    pano = ukfpano.render(frames[index], R, width=512, device="cpu")
    assert pano.shape == expected.shape
    assert np.array_equal(pano, expected)


def test_bad_arrays_raise_clear_errors():
    frames, R = textured_frames(2, seed=1), hard_rotations(2, seed=2)
    with pytest.raises(TypeError, match="frames: expected a uint8 array"):
        ukfpano.render(frames.astype(np.float32), R, device="cpu")
    with pytest.raises(ValueError, match=r"frames: expected shape \(K, H, W, 3\) or \(K, H, W, 4\)"):
        ukfpano.render(frames[..., :2], R, device="cpu")
    with pytest.raises(ValueError, match="R_world_cam: has 1 rows, but frames has 2"):
        ukfpano.render(frames, R[:1], device="cpu")
    with pytest.raises(ValueError, match=r"R_world_cam: expected shape \(K, 3, 3\)"):
        ukfpano.render(frames, R[:, :2], device="cpu")
    with pytest.raises(ValueError, match="the default pinhole model is for 320 x 240 frames"):
        ukfpano.render(frames[:, :100], R, device="cpu")
    with pytest.raises(ValueError, match="frames: frames are 320 x 100 but the camera model is for 320 x 240"):
        ukfpano.render(frames[:, :100], R, camera=ukfpano.Camera(), device="cpu")
    with pytest.raises(ValueError, match="width: must be in"):
        ukfpano.render(frames, R, width=8, device="cpu")
    with pytest.raises(ValueError, match="blend: must be feather, latest or multiband"):
        ukfpano.render(frames, R, blend="max", device="cpu")
    with pytest.raises(ValueError, match="device: must be None, 'cpu'"):
        ukfpano.render(frames, R, device="gpu")


def test_camera_models():
    c = ukfpano.Camera()
    assert (c.kind, c.width, c.height) == ("pinhole", 320, 240)
    wide = ukfpano.Camera("pinhole", 640, 480, fx=500.0, fy=500.0)
    assert (wide.cx, wide.cy) == (319.5, 239.5)
    fisheye = ukfpano.Camera("fisheye", 640, 480, fx=300.0, fy=300.0, distortion=[0.05, 0.0, 0.0, 0.0, 0.0])
    assert fisheye.kind == "fisheye"
    with pytest.raises(ValueError, match="give fx and fy"):
        ukfpano.Camera("fisheye", 640, 480)
    with pytest.raises(ValueError, match="kind: must be pinhole, equiangular, fisheye or radtan"):
        ukfpano.Camera("orthographic")
    with pytest.raises(ValueError, match="Camera: "):
        ukfpano.Camera("pinhole", 640, 480, fx=-1.0, fy=500.0)
