"""Shared fixtures: the data folder and the CLI, found as the C++ tests find them.

Dataset tests read UKFPANO_DATA (default ../shared/data beside the repository); without it they
skip on a developer machine and fail when CI is set (tests/test_support.hpp's
UKFPANO_REQUIRE_DATA). The CLI comparisons run UKFPANO_CLI (default build/apps/ukfpano, the
release preset's), under the same rule.
"""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def in_ci() -> bool:
    return os.environ.get("CI", "") not in ("", "0", "false")


def require(path: pathlib.Path, what: str) -> pathlib.Path:
    if not path.exists():
        if in_ci():
            pytest.fail(f"{what} missing under CI: {path}")
        pytest.skip(f"{what} missing: {path}")
    return path


@pytest.fixture(scope="session")
def data_dir() -> pathlib.Path:
    env = os.environ.get("UKFPANO_DATA")
    return pathlib.Path(env) if env else REPO.parent / "shared" / "data"


@pytest.fixture(scope="session")
def dataset(data_dir):
    """dataset("ese650/imu/imuRaw1.mat") -> the path, or skip (fail under CI) when missing."""
    return lambda relative: require(data_dir / relative, "dataset file")


@pytest.fixture(scope="session")
def cli():
    """cli(args...) -> CompletedProcess of the ukfpano program (text, not checked)."""
    program = require(
        pathlib.Path(os.environ.get("UKFPANO_CLI", REPO / "build" / "apps" / "ukfpano")), "ukfpano program"
    )
    return lambda *args: subprocess.run([str(program), *map(str, args)], capture_output=True, text=True)


@pytest.fixture(scope="session")
def has_vulkan() -> bool:
    import ukfpano

    try:
        ukfpano.render(
            __import__("numpy").zeros((1, 240, 320, 4), "uint8"), __import__("numpy").eye(3)[None], width=16, device=0
        )
        return True
    except ukfpano.NoVulkanDevice:
        return False
