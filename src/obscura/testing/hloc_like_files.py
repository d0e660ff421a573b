#!/usr/bin/python3
"""Writes hloc files for a few images the way hloc itself writes them, for Obscura's tests.

features.h5: SuperPoint-like: 256-D float16 descriptors stored (D, N), float16 keypoints in
hloc's pixel convention (top-left pixel centre at (0, 0)), float16 "scores", "image_size"
(width, height) and the keypoints' "uncertainty" attribute. The detector is OpenCV's SIFT
(no learned model runs here); its 128-D descriptors are embedded isometrically in 256-D
and L2-normalised, so matching them behaves like matching SIFT.

matches.h5: LightGlue-like: int16 "matches0" (-1: unmatched), float16 "matching_scores0",
mutual nearest neighbours with a ratio test. Pairs are stored in every naming hloc has
written: nested "a/b", nested in the other order "b/a", and the old "a_b", in turn; the
last pair is left out of matches.h5 altogether (a pair the matcher never ran on).

global.h5: one "global_descriptor" per image (the mean descriptor, as a stand-in for
NetVLAD), float16.

pairs.txt: every ordered pair of distinct images, one "name0 name1" per line.

Usage: hloc_like_files.py IMAGES_DIR OUT_DIR NAME...
"""
import sys
from pathlib import Path

import cv2
import h5py
import numpy as np


def extract(path, rng_embedding):
    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if image is None:
        raise SystemExit(f"cannot read {path}")
    sift = cv2.SIFT_create(nfeatures=2500)
    keypoints, descriptors = sift.detectAndCompute(image, None)
    xy = np.array([k.pt for k in keypoints], dtype=np.float32)  # OpenCV: hloc's convention
    scores = np.array([k.response for k in keypoints], dtype=np.float32)
    lifted = descriptors.astype(np.float32) @ rng_embedding.T  # (N, 256), distances kept
    lifted /= np.linalg.norm(lifted, axis=1, keepdims=True)
    return {
        "keypoints": xy,
        "scores": scores,
        "descriptors": lifted.T,  # hloc stores (D, N)
        "image_size": np.array(image.shape[:2][::-1]),
    }


def match(d0, d1, ratio=0.8):
    similarity = d0.T.astype(np.float32) @ d1.astype(np.float32)  # (N0, N1), unit vectors
    distance = np.sqrt(np.maximum(2 - 2 * similarity, 0))
    nearest = np.argmin(distance, axis=1)
    best_two = np.partition(distance, 1, axis=1)[:, :2]
    back = np.argmin(distance, axis=0)
    mutual = back[nearest] == np.arange(len(nearest))
    distinct = best_two[:, 0] < ratio * best_two[:, 1]
    matches0 = np.where(mutual & distinct, nearest, -1)
    scores0 = np.where(matches0 >= 0, 1 - best_two[:, 0] / np.maximum(best_two[:, 1], 1e-9), 0)
    return matches0.astype(np.int16), scores0.astype(np.float16)


def names_to_pair(name0, name1, separator="/"):
    return separator.join((name0.replace("/", "-"), name1.replace("/", "-")))


def main():
    images_dir, out_dir, names = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3:]
    out_dir.mkdir(parents=True, exist_ok=True)
    embedding = np.linalg.qr(np.random.default_rng(0).normal(size=(256, 128)))[0].astype(np.float32)
    features = {name: extract(images_dir / name, embedding) for name in names}

    with h5py.File(out_dir / "feats-superpoint-like.h5", "w") as f:
        for name, pred in features.items():
            group = f.create_group(name)
            for key, value in pred.items():
                if value.dtype == np.float32:
                    value = value.astype(np.float16)  # hloc's as_half
                group.create_dataset(key, data=value)
            group["keypoints"].attrs["uncertainty"] = np.float32(1.0)

    with h5py.File(out_dir / "global-like.h5", "w") as f:
        for name, pred in features.items():
            mean = pred["descriptors"].mean(axis=1)
            f.create_group(name).create_dataset("global_descriptor", data=(mean / np.linalg.norm(mean)).astype(np.float16))

    pairs = [(a, b) for a in names for b in names if a != b]
    with open(out_dir / "pairs.txt", "w") as f:
        f.writelines(f"{a} {b}\n" for a, b in pairs)
    unordered = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
    with h5py.File(out_dir / "matches-lightglue-like.h5", "w") as f:
        for i, (a, b) in enumerate(unordered[:-1]):
            variant = i % 3
            if variant == 1:  # stored the other way round
                a, b = b, a
            matches0, scores0 = match(features[a]["descriptors"], features[b]["descriptors"])
            group = f.create_group(names_to_pair(a, b, "_" if variant == 2 else "/"))
            group.create_dataset("matches0", data=matches0)
            group.create_dataset("matching_scores0", data=scores0)

if __name__ == "__main__":
    main()
