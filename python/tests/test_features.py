"""extract / match on real photos and hloc files: matches agree with the ground-truth geometry."""

import numpy as np
import pytest

import obscura
from conftest import read_colmap_images


def test_sift_matches_of_two_fountain_photos_give_the_ground_truth_rotation(fountain):
    images, cameras = read_colmap_images(fountain)
    a = obscura.read_image(str(fountain / "images" / "0004.jpg"))
    b = obscura.read_image(str(fountain / "images" / "0005.jpg"))
    extractor = obscura.Extractor("sift", max_keypoints=4000)
    fa, fb = extractor.extract(a), extractor.extract(b)
    assert 1000 < len(fa) <= 4000 and fa.descriptors.shape == (len(fa), 128)
    assert fa.keypoints.min() >= 0 and fa.keypoints[:, 0].max() <= a.shape[1]
    matches, confidences = obscura.match(fa, fb)
    assert matches.shape[1] == 2 and len(matches) == len(confidences) > 300
    assert np.all(np.diff(confidences) <= 0)  # most confident first
    # SIFT comes as bytes; the same numbers given as uint8 descriptors match identically,
    # given as float32 copies too, while uint8 arrays default to binary (Hamming).
    assert fa.descriptors.dtype == np.uint8 and fa.descriptor_kind == "uint8"
    for kind, dtype in (("uint8", np.uint8), ("float", np.float32)):
        qa = obscura.Features(fa.keypoints, fa.descriptors.astype(dtype), extractor="sift", descriptor_kind=kind)
        qb = obscura.Features(fb.keypoints, fb.descriptors.astype(dtype), extractor="sift", descriptor_kind=kind)
        again, again_confidences = obscura.match(qa, qb)
        np.testing.assert_array_equal(again, matches)
        np.testing.assert_array_equal(again_confidences, confidences)
    assert obscura.Features(fa.keypoints, fa.descriptors, extractor="sift").descriptor_kind == "binary"
    with pytest.raises(ValueError, match="descriptor_kind"):
        obscura.Features(fa.keypoints, fa.descriptors, descriptor_kind="bytes")
    cam_a = obscura.Camera.from_colmap(cameras[images["0004.jpg"][2]])
    cam_b = obscura.Camera.from_colmap(cameras[images["0005.jpg"][2]])
    estimate = obscura.estimate_relative_pose(cam_a, fa.keypoints[matches[:, 0]], cam_b, fb.keypoints[matches[:, 1]])
    assert estimate.success, estimate.failure_reason
    pose_a = obscura.Rigid3d(images["0004.jpg"][0], images["0004.jpg"][1])
    pose_b = obscura.Rigid3d(images["0005.jpg"][0], images["0005.jpg"][1])
    assert obscura.rotation_distance_deg(estimate.cam2_from_cam1, pose_b * pose_a.inverse()) < 1.0


def test_hloc_files_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    features = {
        "db/a.jpg": obscura.Features(rng.uniform(0, 100, (50, 2)), rng.normal(size=(50, 16)).astype(np.float32),
                                     scores=rng.uniform(size=50), image_size=(100, 80)),
        "q.jpg": obscura.Features(rng.uniform(0, 100, (30, 2)), rng.normal(size=(30, 16)).astype(np.float32)),
    }
    path = str(tmp_path / "features.h5")
    obscura.write_hloc_features(path, features)
    assert sorted(obscura.list_hloc_features(path)) == ["db/a.jpg", "q.jpg"]
    back = obscura.read_hloc_features(path, "db/a.jpg")
    np.testing.assert_allclose(back.keypoints, features["db/a.jpg"].keypoints, atol=1e-4)
    np.testing.assert_array_equal(back.descriptors, features["db/a.jpg"].descriptors)
    assert back.image_size == (100, 80)

    matches = np.array([[0, 3], [5, 7], [29, 49]])
    pairs_path = str(tmp_path / "matches.h5")
    obscura.write_hloc_matches(pairs_path, [("q.jpg", "db/a.jpg", 30, matches, np.array([0.9, 0.5, 0.7]))])
    read, confidences = obscura.read_hloc_matches(pairs_path, "q.jpg", "db/a.jpg", num_keypoints0=30, num_keypoints1=50)
    assert sorted(map(tuple, read)) == sorted(map(tuple, matches))
    # Stored the other way round, the pair is read swapped.
    swapped, _ = obscura.read_hloc_matches(pairs_path, "db/a.jpg", "q.jpg")
    assert sorted(map(tuple, swapped)) == sorted(map(tuple, matches[:, ::-1]))
    with pytest.raises(obscura.Error):
        obscura.read_hloc_matches(pairs_path, "q.jpg", "db/a.jpg", num_keypoints0=30, num_keypoints1=10)

    descriptors = {"q.jpg": rng.normal(size=8).astype(np.float32)}
    obscura.write_hloc_global_descriptors(str(tmp_path / "global.h5"), descriptors)
    np.testing.assert_array_equal(obscura.read_hloc_global_descriptors(str(tmp_path / "global.h5"))["q.jpg"],
                                  descriptors["q.jpg"])


def test_features_check_their_arrays():
    with pytest.raises(ValueError, match="scores: expected 3 values"):
        obscura.Features(np.zeros((3, 2)), np.zeros((3, 4), np.float32), scores=np.zeros(2))
    with pytest.raises(obscura.Error):
        obscura.Features(np.zeros((3, 2)), np.zeros((2, 4), np.float32))
