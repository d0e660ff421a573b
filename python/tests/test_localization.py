"""Map.build + Localizer.localize on fountain-P11 give what `obscura localize --json` gives."""

import json
import subprocess

import numpy as np
import pytest

import obscura
from conftest import read_colmap_images

QUERY = "0005.jpg"


@pytest.fixture(scope="module")
def fountain_map(tmp_path_factory, fountain):
    path = tmp_path_factory.mktemp("map") / "fountain.map"
    calls = []
    summary = obscura.Map.build(str(fountain / "images"), str(fountain / "sparse"), str(path), obfuscation="original",
                                retrieval="none", exclude=[QUERY], progress=lambda done, total: calls.append((done, total)))
    assert summary == {"references": 10, "added": 10, "resumed": 0, "complete": True, "added_with_hidden": 0,
                       "added_mean_hidden_share": 0.0}
    assert calls and calls[-1] == (10, 10)
    return path


@pytest.mark.parametrize("solver", ["e5p1", "lt"])
def test_localize_equals_the_cli_and_the_ground_truth(fountain_map, fountain, cli, solver):
    images, cameras = read_colmap_images(fountain)
    qvec, tvec, camera_id = images[QUERY]
    camera_text = cameras[camera_id]
    run = subprocess.run([str(cli), "--quiet", "localize", "--map", str(fountain_map), "--image",
                          str(fountain / "images" / QUERY), "--camera", camera_text, "--solver", solver, "--json"],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    expected = json.loads(run.stdout)

    localizer = obscura.Localizer(str(fountain_map))
    assert localizer.num_references == 10 and localizer.map_scheme == "original"
    result = localizer.localize(obscura.read_image(str(fountain / "images" / QUERY)),
                                obscura.Camera.from_colmap(camera_text), solver=solver, name=QUERY)
    assert result.localized, result.reason
    np.testing.assert_allclose(result.pose.qvec, expected["pose"]["qvec"], atol=1e-9)
    np.testing.assert_allclose(result.pose.tvec, expected["pose"]["tvec"], atol=1e-9)
    assert result.num_inliers == expected["inliers"]
    assert [r.name for r in result.references] == [r["name"] for r in expected["references"]]
    assert set(result.timings) >= {"extract_ms", "match_ms", "pose_ms", "total_ms"}
    assert result.timings["total_ms"] > 0
    # The covariance is the CLI's, in the same parametrization.
    assert result.uncertainty is not None
    np.testing.assert_allclose(result.uncertainty.covariance, expected["uncertainty"]["covariance"], rtol=1e-9)
    assert result.uncertainty.position_sigma == pytest.approx(expected["uncertainty"]["position_sigma"], rel=1e-9)
    assert result.uncertainty.num_points == expected["uncertainty"]["points"]
    assert result.joint_refinement == expected["joint_refinement"]
    # Ground truth: the original images localize to a few centimetres.
    truth = obscura.Rigid3d(qvec, tvec)
    assert obscura.center_distance(result.pose, truth) < 0.05
    assert obscura.rotation_distance_deg(result.pose, truth) < 1.0
    best = result.references[0]
    assert best.inlier_matches.shape == (best.inliers, 4)


def test_degenerate_query_is_not_localized_with_a_reason(fountain_map, fountain):
    images, cameras = read_colmap_images(fountain)
    localizer = obscura.Localizer(str(fountain_map))
    flat = np.full((1024, 1536, 3), 128, np.uint8)
    result = localizer.localize(flat, obscura.Camera.from_colmap(cameras[images[QUERY][2]]))
    assert not result.localized and result.reason
    with pytest.raises(obscura.Error, match="solver"):
        localizer.localize(flat, obscura.Camera.from_colmap(cameras[images[QUERY][2]]), solver="p4p")


def test_map_check_equals_the_cli(fountain_map, cli):
    calls = []
    check = obscura.Map.check(str(fountain_map), neighbours=2, progress=lambda done, total: calls.append((done, total)))
    assert check["references"] == 10 and check["matchable"] == 10 and check["unmatchable"] == []
    assert all(len(r["neighbours"]) == 2 and r["best_beyond_chance"] >= check["min_inliers"]
               for r in check["per_reference"])
    assert calls and calls[-1][0] == calls[-1][1]
    out = subprocess.run([cli, "-q", "map", "check", str(fountain_map), "--neighbours", "2", "--json"],
                         check=True, capture_output=True, text=True).stdout
    assert json.loads(out) == check
    with pytest.raises(obscura.Error, match="neighbours must be >= 1"):
        obscura.Map.check(str(fountain_map), neighbours=0)
