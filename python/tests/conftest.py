"""Shared helpers: where the real data and the CLI are, and synthetic scenes with known truth."""

import os
import pathlib
import shutil

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def data_dir():
    return pathlib.Path(os.environ.get("OBSCURA_DATA", ROOT.parent / "shared" / "data"))


def models_dir():
    return pathlib.Path(os.environ.get("OBSCURA_MODELS", ROOT.parent / "shared" / "models"))


@pytest.fixture(scope="session")
def fountain():
    """fountain-P11 (../shared/data/strecha/fountain-P11), or a skip saying it is absent."""
    scene = data_dir() / "strecha" / "fountain-P11"
    if not (scene / "sparse" / "images.txt").is_file():
        pytest.skip(f"real data absent: {scene} (see ../shared/data/README.md)")
    return scene


@pytest.fixture(scope="session")
def models():
    directory = models_dir()
    if not (directory / "SHA256SUMS").is_file():
        pytest.skip(f"ONNX models absent: {directory}")
    return directory


@pytest.fixture(scope="session")
def cli():
    """The `obscura` binary CTest passes in (OBSCURA_CLI), else build/obscura."""
    path = pathlib.Path(os.environ.get("OBSCURA_CLI", ROOT / "build" / "obscura"))
    if not path.is_file():
        pytest.skip(f"CLI not built: {path}")
    return path


def read_colmap_images(scene):
    """{name: (qvec, tvec, camera_id)} and {camera_id: 'MODEL W H PARAMS'} of a COLMAP text model."""
    cameras = {}
    for line in (scene / "sparse" / "cameras.txt").read_text().splitlines():
        if line and not line.startswith("#"):
            fields = line.split()
            cameras[int(fields[0])] = " ".join(fields[1:])
    images = {}
    lines = [l for l in (scene / "sparse" / "images.txt").read_text().splitlines() if not l.startswith("#")]
    for line in lines[::2]:
        fields = line.split()
        images[fields[9]] = (np.array(fields[1:5], float), np.array(fields[5:8], float), int(fields[8]))
    return images, cameras


def random_rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def points_in_front(rng, R, t, n, depth=(2.0, 10.0)):
    """World points that lie in front of camera (R, t) (world-to-camera), with their camera coordinates."""
    in_camera = np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), np.ones(n)])
    in_camera *= rng.uniform(*depth, n)[:, None]
    world = (in_camera - t) @ R  # R^T (x - t) row by row
    return world, in_camera
