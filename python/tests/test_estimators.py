"""LO-RANSAC estimators on synthetic scenes with outliers: the known pose comes back."""

import numpy as np
import pytest

import obscura
from conftest import points_in_front, random_rotation

CAMERA = obscura.Camera.from_colmap("PINHOLE 1000 800 800 800 500 400")


def look_at_pose(rng, center):
    """A camera at `center` looking at the origin (world-to-camera)."""
    z = -np.asarray(center, float)
    z /= np.linalg.norm(z)
    x = np.cross([0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return obscura.Rigid3d.from_center(np.vstack([x, y, z]), center)


def scene_points(rng, n):
    return np.column_stack([rng.uniform(-5, 5, n), rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)])


def visible(pose, world):
    in_camera = pose.transform(world)
    pixels = CAMERA.project(in_camera)
    ok = (in_camera[:, 2] > 0.5) & (pixels[:, 0] >= 0) & (pixels[:, 1] >= 0) & (pixels[:, 0] < 1000) & (pixels[:, 1] < 800)
    return pixels, ok


def test_absolute_pose_recovers_the_pose_despite_40_percent_outliers():
    rng = np.random.default_rng(1)
    query = look_at_pose(rng, [1.0, -11.0, 0.5])
    world = scene_points(rng, 2000)
    pixels, ok = visible(query, world)
    world, pixels = world[ok][:500], pixels[ok][:500]
    outliers = rng.uniform(size=len(pixels)) < 0.4
    pixels[outliers] = rng.uniform([0, 0], [1000, 800], (outliers.sum(), 2))
    pixels += rng.normal(scale=0.5, size=pixels.shape)
    estimate = obscura.estimate_absolute_pose(CAMERA, pixels, world, ransac=obscura.RansacOptions(max_error=4, seed=3))
    assert estimate.success, estimate.failure_reason
    assert obscura.rotation_distance_deg(estimate.cam_from_world, query) < 0.1
    assert obscura.center_distance(estimate.cam_from_world, query) < 0.05
    (mask,) = estimate.inliers
    assert mask.dtype == bool and mask.shape == (len(pixels),)
    # Nearly every true inlier is found, and few outliers slip in (those landing near their true pixel).
    assert (mask & ~outliers).sum() > 0.95 * (~outliers).sum()
    assert (mask & outliers).sum() < 0.05 * outliers.sum()
    stats = estimate.statistics
    assert stats.num_inliers == estimate.num_inliers == mask.sum()
    assert 0 < stats.iterations <= 10000 and stats.inlier_ratio == pytest.approx(mask.mean())


def test_relative_pose_recovers_rotation_and_baseline_direction():
    rng = np.random.default_rng(2)
    cam1, cam2 = look_at_pose(rng, [-2.0, -11.0, 0.5]), look_at_pose(rng, [2.0, -10.0, 1.0])
    world = scene_points(rng, 3000)
    p1, ok1 = visible(cam1, world)
    p2, ok2 = visible(cam2, world)
    ok = ok1 & ok2
    p1, p2 = p1[ok][:400], p2[ok][:400]
    outliers = rng.uniform(size=len(p1)) < 0.3
    p2[outliers] = rng.uniform([0, 0], [1000, 800], (outliers.sum(), 2))
    estimate = obscura.estimate_relative_pose(CAMERA, p1, CAMERA, p2, ransac=obscura.RansacOptions(max_error=1, seed=0))
    assert estimate.success, estimate.failure_reason
    truth = cam2 * cam1.inverse()
    assert obscura.rotation_distance_deg(estimate.cam2_from_cam1, truth) < 0.1
    direction = truth.tvec / np.linalg.norm(truth.tvec)
    assert np.degrees(np.arccos(np.clip(estimate.cam2_from_cam1.tvec @ direction, -1, 1))) < 1.0
    assert estimate.inlier_parallax_deg.shape == (estimate.num_inliers,)
    assert estimate.inliers[~outliers].mean() > 0.95


def test_semi_generalized_pose_recovers_the_metric_query_pose():
    rng = np.random.default_rng(3)
    query = look_at_pose(rng, [0.5, -11.0, 0.3])
    references = [look_at_pose(rng, c) for c in ([-3.0, -10.0, 0.0], [3.0, -10.5, 0.8], [0.0, -8.0, 1.5])]
    world = scene_points(rng, 3000)
    views = []
    all_outliers = []
    for reference in references:
        q, okq = visible(query, world)
        r, okr = visible(reference, world)
        ok = okq & okr
        q, r = q[ok][:150], r[ok][:150]
        outliers = rng.uniform(size=len(q)) < 0.3
        r[outliers] = rng.uniform([0, 0], [1000, 800], (outliers.sum(), 2))
        views.append(obscura.ReferenceView(reference, CAMERA, q, r))
        all_outliers.append(outliers)
    for scale in ("consensus", "sampled"):
        estimate = obscura.estimate_semi_generalized_pose(
            CAMERA, views, ransac=obscura.RansacOptions(max_error=1, seed=0), scale=scale)
        assert estimate.success, estimate.failure_reason
        assert obscura.rotation_distance_deg(estimate.cam_from_world, query) < 0.1
        assert obscura.center_distance(estimate.cam_from_world, query) < 0.05
        assert len(estimate.inliers) == len(views)
        for mask, outliers in zip(estimate.inliers, all_outliers):
            assert mask[~outliers].mean() > 0.9
    with pytest.raises(obscura.Error, match="scale"):
        obscura.estimate_semi_generalized_pose(CAMERA, views, scale="random")


def test_estimators_fail_with_a_reason_on_degenerate_data():
    estimate = obscura.estimate_absolute_pose(CAMERA, np.zeros((2, 2)), np.zeros((2, 3)))
    assert not estimate.success and estimate.failure_reason


def test_estimators_report_bad_options_and_sizes():
    with pytest.raises(obscura.Error, match="confidence"):
        obscura.RansacOptions(confidence=2.0)
    with pytest.raises(obscura.Error):
        obscura.estimate_absolute_pose(CAMERA, np.zeros((5, 2)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"points2D: expected shape \(N, 2\)"):
        obscura.estimate_absolute_pose(CAMERA, np.zeros((5, 3)), np.zeros((5, 3)))
