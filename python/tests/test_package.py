"""The installed package: what it exports, and the type stubs editors complete it from."""

import pathlib

import ukfpano


def test_every_exported_name_exists():
    missing = [name for name in ukfpano.__all__ if not hasattr(ukfpano, name)]
    assert missing == []


def test_type_stubs_are_installed():
    package = pathlib.Path(ukfpano.__file__).parent
    assert (package / "py.typed").exists()
    stub = (package / "_ukfpano.pyi").read_text()
    for declaration in ("def estimate(t: numpy.typing.ArrayLike", "class OrientationFilter:", "def load_vicon(", "class Camera:"):
        assert declaration in stub, declaration


def test_errors_are_the_clis_kinds():
    assert issubclass(ukfpano.InputError, ValueError)
    for error in (ukfpano.AlignmentRefused, ukfpano.NoVulkanDevice, ukfpano.VulkanError):
        assert issubclass(error, RuntimeError)
