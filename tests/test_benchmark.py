"""The benchmark metric on literal arrays, and the evaluate / bench commands on benchmark maps.

Tests that need ../shared/datasets/ipa skip when it is absent (a user's clone); CI has it.
"""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from segmentation.metrics import changed_fraction, gt_rooms, score

IPA = Path(os.environ.get("REGIONMAP_IPA_DIR", Path(__file__).resolve().parents[2] / "shared/datasets/ipa"))
needs_ipa = pytest.mark.skipif(
    not (IPA / "office_a_gt_segmentation.png").exists(),
    reason=f"benchmark maps not found at {IPA} (set REGIONMAP_IPA_DIR)",
)


def test_score_worked_example():
    rooms = np.zeros((20, 40), int)
    rooms[:, :20] = 1
    rooms[:, 20:] = 2
    half = np.zeros((20, 40), int)
    half[:, :30] = 1  # one segment over room 1 and half of room 2
    half[:, 30:] = 2
    s = score(rooms, half, min_pixels=0)
    assert s.precision == pytest.approx(100 * (400 / 600 + 200 / 200) / 2)
    assert s.recall == pytest.approx(100 * (400 / 400 + 200 / 400) / 2)


def test_small_rooms_and_segments_are_dropped():
    rooms = np.zeros((30, 30), int)
    rooms[:20, :] = 1
    rooms[25:, :5] = 2  # 25 pixels: dropped at min_pixels=100
    labels = np.zeros((30, 30), int)
    labels[:20, :] = 7
    labels[0, 0] = 9  # a one-pixel segment: dropped
    s = score(rooms, labels)
    assert (s.n_rooms, s.n_segments) == (1, 1)
    assert s.recall == pytest.approx(100 * 599 / 600)


def test_gt_rooms_are_8_connected():
    free = np.zeros((30, 30), bool)
    free[:12, :12] = True
    free[12:24, 12:24] = True  # touches the first block only at a corner
    assert gt_rooms(free).max() == 1


def test_changed_fraction():
    a = np.zeros((10, 10), int)
    a[:, :5], a[:, 5:] = 1, 2
    b = a.copy()
    b[:, 4] = 2  # one column moves to the other region
    assert changed_fraction(a, b) == pytest.approx(0.1)
    assert changed_fraction(a, np.where(a > 0, 3 - a, 0)) == 0.0  # renumbering is no change


@pytest.fixture(scope="module")
def small_dataset(tmp_path_factory):
    if not (IPA / "Freiburg52_scan.png").exists():
        pytest.skip(f"benchmark maps not found at {IPA}")
    d = tmp_path_factory.mktemp("ipa")
    for suffix in ("", "_furnitures", "_gt_segmentation"):
        (d / f"Freiburg52_scan{suffix}.png").symlink_to(IPA / f"Freiburg52_scan{suffix}.png")
    return d


@needs_ipa
def test_evaluate_scores_polygons_like_the_raster(small_dataset, tmp_path):
    out = tmp_path / "r.json"
    done = subprocess.run(
        ["regionmap", "evaluate", str(small_dataset), "--json", str(out), "--render", str(tmp_path / "png")],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "plain     mean recall" in done.stdout and "furnished mean recall" in done.stdout
    runs = json.loads(out.read_text())["runs"][0]["json"]["maps"]
    assert {(m["name"], m["variant"]) for m in runs} == {
        ("Freiburg52_scan", "plain"),
        ("Freiburg52_scan", "furnished"),
    }
    for m in runs:
        assert (
            abs(m["recall"] - m["raster_recall"]) <= 0.5
            and abs(m["precision"] - m["raster_precision"]) <= 0.5
        )
        assert m["recall"] > 85 and m["precision"] > 85  # the default cuts this office's doors
    assert (tmp_path / "png" / "Freiburg52_scan_plain.png").stat().st_size > 1000


@needs_ipa
def test_spectral_with_true_room_count_per_seed(small_dataset):
    done = subprocess.run(
        [
            "regionmap",
            "evaluate",
            str(small_dataset),
            "--method",
            "spectral",
            "--k-from-gt",
            "--seeds",
            "0,1",
            "--variants",
            "plain",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert done.stdout.count("-- seed") == 2


@needs_ipa
def test_bench_prints_stage_table_and_stability(small_dataset):
    done = subprocess.run(
        ["regionmap", "bench", str(small_dataset), "--stability"], capture_output=True, text=True, check=True
    )
    for word in ("quadtree", "median", "max", "stability (padded): mean 0.00 %", "stability (anchor): mean"):
        assert word in done.stdout
