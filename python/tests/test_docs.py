"""docs/python.md's walk-through: its python code blocks run in order, as one notebook."""

import os
import re

import pytest

from conftest import REPO

#: What the walk-through's text claims, with room: the estimate of set 8 is within 0.6 deg of
#: Vicon (docs/filter.md has the figures), the offset estimate is confident (0.71 measured),
#: and the frames cover about a quarter of the panorama (27 % measured).
MAX_GEODESIC_MEAN_DEG = 2.0
MIN_OFFSET_CONFIDENCE = 0.5
MIN_COVERED_FRACTION = 0.2


def doc_cells():
    text = (REPO / "docs" / "python.md").read_text()
    return re.findall(r"^```python\n(.*?)^```$", text, flags=re.S | re.M)


def test_the_walkthrough_has_its_cells():
    assert len(doc_cells()) >= 5


@pytest.mark.dataset
def test_walkthrough_runs(dataset, data_dir, tmp_path, monkeypatch):
    for needed in ("ese650/imu/imuRaw8.mat", "ese650/vicon/viconRot8.mat", "synthetic/cam8_jordan_pond_1hz.mat"):
        dataset(needed)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("UKFPANO_DATA", str(data_dir.resolve()))
    namespace = {}
    for k, cell in enumerate(doc_cells()):
        exec(compile(cell, f"docs/python.md cell {k + 1}", "exec"), namespace)
    for image in ("rpy.png", "panorama.png", "panorama_refined.png"):
        assert (tmp_path / image).stat().st_size > 0
    # What the text says of the walk-through's results.
    assert namespace["offset"]["confidence"] > MIN_OFFSET_CONFIDENCE
    assert namespace["metrics"]["geodesic_mean_deg"] < MAX_GEODESIC_MEAN_DEG
    assert (namespace["pano"][..., 3] > 0).mean() > MIN_COVERED_FRACTION
