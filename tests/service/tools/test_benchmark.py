"""The evaluate / bench commands on benchmark maps.

Tests that need ../shared/datasets/ipa skip when it is absent (a user's clone); CI has it.
"""

import json
import os
import subprocess
from pathlib import Path

import pytest

IPA = Path(os.environ.get("REGIONMAP_TEST_IPA_DIR",
                          Path(__file__).resolve().parents[4] / "shared/datasets/ipa"))


needs_ipa = pytest.mark.skipif(
    not (IPA / "office_a_gt_segmentation.png").exists(),
    reason=f"benchmark maps not found at {IPA} (set REGIONMAP_TEST_IPA_DIR)",
)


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
