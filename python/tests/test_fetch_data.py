"""scripts/fetch_data.sh offline: a raw copy in openMVG's SfM_quality_evaluation layout, written
here from the shared fountain-P11 model (full-size photos, Strecha .camera files), must convert
back to that model: the same intrinsics and poses, photos at 1536x1024."""

import pathlib
import shutil
import subprocess

import cv2
import numpy as np
import pytest

from conftest import ROOT


def read_model(sparse):
    cameras = {}
    for line in (sparse / "cameras.txt").read_text().splitlines():
        if line and not line.startswith("#"):
            p = line.split()
            cameras[int(p[0])] = (p[1], int(p[2]), int(p[3]), [float(v) for v in p[4:]])
    images = {}
    lines = [l for l in (sparse / "images.txt").read_text().splitlines() if not l.startswith("#")]
    for line in lines[0::2]:
        p = line.split()
        images[p[9]] = (np.array([float(v) for v in p[1:5]]), np.array([float(v) for v in p[5:8]]), cameras[int(p[8])])
    return images


def rotation(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def write_raw_copy(scene, raw_root):
    """The upstream layout with full-size (3072x2048) photos and Strecha .camera files."""
    raw = raw_root / "Benchmarking_Camera_Calibration_2008" / "fountain-P11"
    (raw / "images").mkdir(parents=True)
    (raw / "gt_dense_cameras").mkdir()
    for name, (q, t, (model, width, height, params)) in read_model(scene / "sparse").items():
        assert model == "PINHOLE"
        fx, fy, cx, cy = params
        K = np.array([[2 * fx, 0, 2 * cx - 0.5], [0, 2 * fy, 2 * cy - 0.5], [0, 0, 1]])
        R = rotation(q).T  # Strecha's R: P = K [R^T | -R^T C]
        C = -R @ t
        lines = [" ".join(f"{v:.17g}" for v in row) for row in K]
        lines += ["0 0 0"] + [" ".join(f"{v:.17g}" for v in row) for row in R]
        lines += [" ".join(f"{v:.17g}" for v in C), f"{2 * width} {2 * height}"]
        (raw / "gt_dense_cameras" / f"{name}.camera").write_text("\n".join(lines) + "\n")
        photo = cv2.imread(str(scene / "images" / name))
        cv2.imwrite(str(raw / "images" / name), cv2.resize(photo, (2 * width, 2 * height)), [cv2.IMWRITE_JPEG_QUALITY, 90])
    return raw


def fetch(raw_root, out):
    return subprocess.run([str(ROOT / "scripts" / "fetch_data.sh"), "--from", str(raw_root), str(out)],
                          env={"PATH": "/usr/bin:/bin", "OBSCURA_FETCH_ONLY_FOUNTAIN": "1"},
                          capture_output=True, text=True)


def test_fetch_data_converts_the_upstream_layout_into_the_shared_model(fountain, tmp_path):
    if shutil.which("sha256sum") is None:
        pytest.skip("sha256sum absent")
    raw = write_raw_copy(fountain, tmp_path / "upstream")
    out = tmp_path / "data"
    run = fetch(tmp_path / "upstream", out)
    assert run.returncode == 0, run.stderr

    expected = read_model(fountain / "sparse")
    converted = read_model(out / "strecha" / "fountain-P11" / "sparse")
    assert sorted(converted) == sorted(expected)
    for name, (q, t, (model, width, height, params)) in expected.items():
        cq, ct, (cmodel, cwidth, cheight, cparams) = converted[name]
        assert (cmodel, cwidth, cheight) == (model, width, height)
        assert np.allclose(cparams, params, atol=1e-6), name
        assert np.allclose(rotation(cq), rotation(q), atol=1e-9), name
        assert np.allclose(ct, t, atol=1e-6), name
        photo = cv2.imread(str(out / "strecha" / "fountain-P11" / "images" / name))
        assert photo.shape == (height, width, 3)

    # Later runs check the raw files against the sums the first one wrote.
    assert (out / "raw" / "fountain-P11" / "SHA256SUMS").read_text().count("\n") == 2 * len(expected)
    assert fetch(tmp_path / "upstream", out).returncode == 0
    damaged = out / "raw" / "fountain-P11" / "gt_dense_cameras" / "0004.jpg.camera"
    damaged.write_text(damaged.read_text().replace("0 0 0", "0 0 1", 1))
    run = fetch(tmp_path / "upstream", out)
    assert run.returncode != 0
    assert "SHA256SUMS" in run.stderr
    assert (out / "strecha" / "fountain-P11" / "sparse" / "images.txt").is_file()  # the old scene stays


def test_a_malformed_camera_file_is_named(fountain, tmp_path):
    raw = write_raw_copy(fountain, tmp_path / "upstream")
    (raw / "gt_dense_cameras" / "0002.jpg.camera").write_text("1 2 3\n")
    run = fetch(tmp_path / "upstream", tmp_path / "data")
    assert run.returncode != 0
    assert "0002.jpg.camera: expected 26 numbers" in run.stderr
    assert not (tmp_path / "data" / "strecha" / "fountain-P11").exists()
    assert not (tmp_path / "data" / "strecha" / "fountain-P11.partial").exists()
