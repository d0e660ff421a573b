"""Minimal solvers on synthetic scenes with known truth: the true pose is among the solutions."""

import numpy as np
import pytest

import obscura
from conftest import points_in_front, random_rotation


def closest(poses, R, t):
    return min(poses, key=lambda p: np.linalg.norm(p.R - R) + np.linalg.norm(p.tvec - t))


@pytest.mark.parametrize("seed", range(5))
def test_p3p_recovers_the_true_pose(seed):
    rng = np.random.default_rng(seed)
    R, t = random_rotation(rng), rng.normal(size=3)
    world, in_camera = points_in_front(rng, R, t, 3)
    bearings = in_camera / np.linalg.norm(in_camera, axis=1, keepdims=True)
    poses = obscura.p3p(bearings, world)
    assert 1 <= len(poses) <= 4
    best = closest(poses, R, t)
    np.testing.assert_allclose(best.R, R, atol=1e-8)
    np.testing.assert_allclose(best.tvec, t, atol=1e-8)


def test_p3p_rejects_bearings_that_are_not_unit_vectors():
    with pytest.raises(ValueError, match="unit vectors"):
        obscura.p3p(np.array([[0.1, 0.2, 1.0]] * 3), np.eye(3))


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


@pytest.mark.parametrize("seed", range(5))
def test_essential_5pt_and_decomposition_recover_the_relative_pose(seed):
    rng = np.random.default_rng(seed)
    R = random_rotation(rng)
    t = rng.normal(size=3)
    t /= np.linalg.norm(t)
    x1 = np.column_stack([rng.uniform(-1, 1, 5), rng.uniform(-1, 1, 5), np.ones(5)]) * rng.uniform(2, 8, (5, 1))
    x2 = x1 @ R.T + t
    essentials = obscura.essential_5pt(x1, x2)
    assert 1 <= len(essentials) <= 10
    for E in essentials:
        np.testing.assert_allclose(np.einsum("ij,jk,ik->i", x2, E, x1), 0, atol=1e-8)
    truth = skew(t) @ R
    truth *= np.sqrt(2) / np.linalg.norm(truth)
    assert min(min(np.linalg.norm(E - truth), np.linalg.norm(E + truth)) for E in essentials) < 1e-6
    poses = [p for E in essentials for p in obscura.relative_poses_from_essential(E, x1, x2)]
    best = closest(poses, R, t)
    np.testing.assert_allclose(best.R, R, atol=1e-6)
    np.testing.assert_allclose(best.tvec, t, atol=1e-6)


@pytest.mark.parametrize("seed", range(5))
def test_e5p1_recovers_the_query_pose_with_its_scale(seed):
    rng = np.random.default_rng(seed)
    query = obscura.Rigid3d.from_matrix(random_rotation(rng), rng.normal(size=3))
    # References near the query, looking roughly the same way, so the points are seen by all.
    a = obscura.Rigid3d.from_center(query.R, query.center() + rng.normal(scale=0.5, size=3))
    b = obscura.Rigid3d.from_center(query.R, query.center() + rng.normal(scale=0.5, size=3))
    world, in_query = points_in_front(rng, query.R, query.tvec, 6, depth=(4.0, 8.0))
    in_a, in_b = a.transform(world), b.transform(world)
    poses = obscura.e5p1(in_query[:5], in_a[:5], in_query[5], in_b[5], a, b)
    assert poses
    best = closest(poses, query.R, query.tvec)
    np.testing.assert_allclose(best.R, query.R, atol=1e-6)
    np.testing.assert_allclose(best.tvec, query.tvec, atol=1e-6)


def test_solvers_check_their_array_shapes():
    with pytest.raises(ValueError, match=r"x1: expected 5 rows"):
        obscura.essential_5pt(np.ones((4, 3)), np.ones((5, 3)))
    with pytest.raises(ValueError, match=r"bearings: expected shape \(N, 3\), got \(3, 2\)"):
        obscura.p3p(np.ones((3, 2)), np.ones((3, 3)))
