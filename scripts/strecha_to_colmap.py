#!/usr/bin/env python3
"""Converts a Strecha scene as openMVG's SfM_quality_evaluation redistributes it (images/ and
gt_dense_cameras/NAME.camera) into what the demo and eval read: images/ (downscaled by
--scale) and sparse/{cameras,images,points3D}.txt, a COLMAP text model.

A .camera file holds 26 numbers: K (3x3, row-major), 3 radial distortion terms (0 for
these scenes), R (3x3), the camera centre C, and the image width and height. The
projection is P = K [Rᵀ | −Rᵀ C], so COLMAP's world-to-camera pose is (Rᵀ, −Rᵀ C).
Strecha's K puts the centre of the top-left pixel at (0, 0), COLMAP at (0.5, 0.5): the
principal point moves by +0.5 before scaling, and scaling by s maps a pixel coordinate
u to s·u (centre-aligned resize). Focal lengths scale by s.

Usage: /usr/bin/python3 scripts/strecha_to_colmap.py RAW_SCENE OUT_SCENE [--scale 0.5]
(needs NumPy and OpenCV: Debian's python3-numpy, python3-opencv)
"""

import argparse
import math
import os
import pathlib
import sys
import tempfile

import cv2
import numpy as np


def fail(message):
    sys.exit(f"strecha_to_colmap: {message}")


def read_camera_file(path):
    try:
        values = [float(v) for v in path.read_text().split()]
    except ValueError as e:
        fail(f"{path}: not a Strecha .camera file ({e})")
    if len(values) != 26:
        fail(f"{path}: expected 26 numbers (K, distortion, R, centre, size), got {len(values)}")
    K = np.array(values[0:9]).reshape(3, 3)
    distortion = values[9:12]
    R = np.array(values[12:21]).reshape(3, 3)
    C = np.array(values[21:24])
    width, height = int(round(values[24])), int(round(values[25]))
    if any(abs(d) > 0 for d in distortion):
        fail(f"{path}: radial distortion {distortion} is not supported (PINHOLE only)")
    if abs(K[0, 1]) > 1e-9 or np.abs(K[2] - [0, 0, 1]).max() > 1e-9:
        fail(f"{path}: K has skew or a last row other than (0, 0, 1)")
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0:
        fail(f"{path}: R is not a rotation")
    return K, R, C, width, height


def quaternion_wxyz(M):
    """Unit quaternion (w, x, y, z) with w >= 0 of a rotation matrix."""
    trace = M[0, 0] + M[1, 1] + M[2, 2]
    if trace > 0:
        s = 2 * math.sqrt(trace + 1)
        q = [s / 4, (M[2, 1] - M[1, 2]) / s, (M[0, 2] - M[2, 0]) / s, (M[1, 0] - M[0, 1]) / s]
    elif M[0, 0] > M[1, 1] and M[0, 0] > M[2, 2]:
        s = 2 * math.sqrt(1 + M[0, 0] - M[1, 1] - M[2, 2])
        q = [(M[2, 1] - M[1, 2]) / s, s / 4, (M[0, 1] + M[1, 0]) / s, (M[0, 2] + M[2, 0]) / s]
    elif M[1, 1] > M[2, 2]:
        s = 2 * math.sqrt(1 + M[1, 1] - M[0, 0] - M[2, 2])
        q = [(M[0, 2] - M[2, 0]) / s, (M[0, 1] + M[1, 0]) / s, s / 4, (M[1, 2] + M[2, 1]) / s]
    else:
        s = 2 * math.sqrt(1 + M[2, 2] - M[0, 0] - M[1, 1])
        q = [(M[1, 0] - M[0, 1]) / s, (M[0, 2] + M[2, 0]) / s, (M[1, 2] + M[2, 1]) / s, s / 4]
    q = np.array(q) / np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def write_atomic(path, text):
    with tempfile.NamedTemporaryFile("w", dir=path.parent, delete=False) as f:
        f.write(text)
        temp = f.name
    os.replace(temp, path)


def convert(raw, out, scale):
    images_dir, cameras_dir = raw / "images", raw / "gt_dense_cameras"
    if not images_dir.is_dir() or not cameras_dir.is_dir():
        fail(f"{raw}: expected images/ and gt_dense_cameras/ (openMVG's SfM_quality_evaluation layout)")
    names = sorted(p.name for p in images_dir.iterdir() if p.suffix.lower() in (".jpg", ".jpeg", ".png"))
    if not names:
        fail(f"{images_dir}: no images")
    (out / "images").mkdir(parents=True, exist_ok=True)
    (out / "sparse").mkdir(parents=True, exist_ok=True)
    cameras = ["# Camera list with one line of data per camera:", "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]",
               f"# Number of cameras: {len(names)}"]
    images = ["# Image list with two lines of data per image:",
              "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME", "#   POINTS2D[] as (X, Y, POINT3D_ID)",
              f"# Number of images: {len(names)}"]
    for index, name in enumerate(names, start=1):
        camera_file = cameras_dir / (name + ".camera")
        if not camera_file.is_file():
            fail(f"{camera_file}: missing (every image needs its .camera file)")
        K, R, C, width, height = read_camera_file(camera_file)
        image = cv2.imread(str(images_dir / name), cv2.IMREAD_COLOR)
        if image is None:
            fail(f"{images_dir / name}: not a readable image")
        if image.shape[1] != width or image.shape[0] != height:
            fail(f"{images_dir / name}: image is {image.shape[1]}x{image.shape[0]}, its .camera says {width}x{height}")
        new_width, new_height = int(round(width * scale)), int(round(height * scale))
        if abs(new_width - width * scale) > 1e-9 or abs(new_height - height * scale) > 1e-9:
            fail(f"--scale {scale} does not map {width}x{height} to whole pixels")
        resized = image if scale == 1 else cv2.resize(image, (new_width, new_height), interpolation=cv2.INTER_AREA)
        if not cv2.imwrite(str(out / "images" / name), resized, [cv2.IMWRITE_JPEG_QUALITY, 95]):
            fail(f"{out / 'images' / name}: cannot write")
        fx, fy = K[0, 0] * scale, K[1, 1] * scale
        cx, cy = (K[0, 2] + 0.5) * scale, (K[1, 2] + 0.5) * scale
        cameras.append(f"{index} PINHOLE {new_width} {new_height} {fx:.6f} {fy:.6f} {cx:.6f} {cy:.6f}")
        rotation = R.T
        translation = -R.T @ C
        q = quaternion_wxyz(rotation)
        images.append(f"{index} {q[0]:.12f} {q[1]:.12f} {q[2]:.12f} {q[3]:.12f} "
                      f"{translation[0]:.9f} {translation[1]:.9f} {translation[2]:.9f} {index} {name}")
        images.append("")
    write_atomic(out / "sparse" / "cameras.txt", "\n".join(cameras) + "\n")
    write_atomic(out / "sparse" / "images.txt", "\n".join(images) + "\n")
    write_atomic(out / "sparse" / "points3D.txt", "# 3D point list with one line of data per point:\n"
                 "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
                 "# Number of points: 0\n")
    return len(names)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("raw", type=pathlib.Path)
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument("--scale", type=float, default=0.5)
    args = parser.parse_args()
    if not 0 < args.scale <= 1:
        fail(f"--scale: expected in (0, 1], got {args.scale}")
    count = convert(args.raw, args.out, args.scale)
    print(f"{args.out}: {count} images, COLMAP text model in sparse/")


if __name__ == "__main__":
    main()
