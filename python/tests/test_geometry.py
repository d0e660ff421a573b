import numpy as np
import pytest

import obscura


def test_camera_from_colmap_round_trips_and_projects_back():
    camera = obscura.Camera.from_colmap("PINHOLE 1536 1024 1381.5 1382 768.25 512.5")
    assert camera.model == "PINHOLE" and (camera.width, camera.height) == (1536, 1024)
    assert obscura.Camera.from_colmap(camera.to_colmap()) == camera
    # The principal point is the pixel of the optical axis.
    np.testing.assert_allclose(camera.project(np.array([0.0, 0.0, 5.0])), [768.25, 512.5])
    points = np.array([[0.3, -0.2, 4.0], [-1.0, 0.5, 7.0], [0.0, 0.1, 2.0]])
    pixels = camera.project(points)
    assert pixels.shape == (3, 2)
    np.testing.assert_allclose(pixels[0], [768.25 + 1381.5 * 0.3 / 4, 512.5 - 1382 * 0.2 / 4])
    bearings = camera.unproject(pixels)
    np.testing.assert_allclose(bearings, points / np.linalg.norm(points, axis=1, keepdims=True), atol=1e-12)


def test_distorted_camera_unprojects_what_it_projects():
    camera = obscura.Camera("OPENCV", 1000, 800, [800, 810, 500, 400, -0.1, 0.02, 0.001, -0.002])
    points = np.array([[0.2, 0.1, 1.0], [-0.3, 0.25, 1.0]])
    bearings = camera.unproject(camera.project(points))
    np.testing.assert_allclose(bearings, points / np.linalg.norm(points, axis=1, keepdims=True), atol=1e-9)


def test_rigid3d_composes_inverts_and_reports_centre():
    rng = np.random.default_rng(0)
    q = rng.normal(size=4)
    pose = obscura.Rigid3d(q, [1.0, -2.0, 3.0])
    np.testing.assert_allclose(pose.qvec, q / np.linalg.norm(q), atol=1e-12)
    identity = pose * pose.inverse()
    np.testing.assert_allclose(identity.R, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(identity.tvec, 0, atol=1e-12)
    np.testing.assert_allclose(pose.transform(pose.center()), 0, atol=1e-12)
    np.testing.assert_allclose(pose.matrix(), np.column_stack([pose.R, pose.tvec]))
    other = obscura.Rigid3d.from_matrix(pose.R, pose.tvec + [0, 0, 0.5])
    assert obscura.center_distance(pose, other) == pytest.approx(0.5)
    assert obscura.rotation_distance_deg(pose, other) == pytest.approx(0, abs=1e-6)


def test_bad_camera_text_raises_the_library_message():
    with pytest.raises(obscura.Error, match="PINHOLE"):
        obscura.Camera.from_colmap("FISHEYE 100 100 1 2 3")
    with pytest.raises(obscura.Error):
        obscura.Camera("PINHOLE", 100, 100, [1, 2, 3])
