#!/usr/bin/env python3
"""Python call overhead of obscura.p3p and obscura.estimate_absolute_pose against the C++
Google Benchmark (BM_P3P, BM_P3PRansac in bench/geometry_bench.cc), measured in the same run.

    /usr/bin/python3 python/bench/overhead.py [--build build]

The Python side draws instances from the same distributions as the C++ benchmark (random
P3P instances; 1000 correspondences, 1 px noise, 50 % outliers, f = 800 px) and, like it,
cycles through pre-generated instances and bumps the RANSAC seed on every call.
"""

import argparse
import json
import pathlib
import subprocess
import sys
import timeit

import numpy as np


def cpp_times(bench, repetitions):
    """Seconds per iteration of BM_P3P and BM_P3PRansac (median over repetitions)."""
    run = subprocess.run([str(bench), "--benchmark_filter=^BM_P3P(Ransac)?$", "--benchmark_format=json",
                          f"--benchmark_repetitions={repetitions}", "--benchmark_report_aggregates_only=true"],
                         check=True, capture_output=True, text=True)
    scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
    times = {}
    for entry in json.loads(run.stdout)["benchmarks"]:
        if entry.get("aggregate_name") == "median":
            times[entry["run_name"]] = entry["real_time"] * scale[entry["time_unit"]]
    return times["BM_P3P"], times["BM_P3PRansac"]


def random_rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def p3p_instances(rng, n=1024):
    instances = []
    for _ in range(n):
        R, t = random_rotation(rng), rng.normal(size=3)
        in_camera = np.column_stack([rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), np.ones(3)]) * rng.uniform(1, 10, (3, 1))
        bearings = in_camera / np.linalg.norm(in_camera, axis=1, keepdims=True)
        instances.append((bearings, (in_camera - t) @ R))
    return instances


def absolute_pose_problem(obscura, rng):
    camera = obscura.Camera.from_colmap("PINHOLE 1000 800 800 800 500 400")
    center = np.array([rng.uniform(-6, 6), rng.uniform(-14, -8), rng.uniform(-1.5, 1.5)])
    z = np.array([rng.uniform(-1, 1), 0, rng.uniform(-0.5, 0.5)]) - center
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    pose = obscura.Rigid3d.from_center(np.vstack([x, np.cross(z, x), z]), center)
    points2D, points3D = [], []
    while len(points2D) < 1000:
        X = np.array([rng.uniform(-5, 5), rng.uniform(-2, 2), rng.uniform(-2, 2)])
        Xc = pose.transform(X)
        if Xc[2] < 0.5:
            continue
        pixel = camera.project(Xc)
        if not (0 <= pixel[0] < 1000 and 0 <= pixel[1] < 800):
            continue
        if rng.uniform() < 0.5:
            pixel = np.array([rng.uniform(0, 1000), rng.uniform(0, 800)])
        points2D.append(pixel + rng.normal(size=2))
        points3D.append(X)
    return camera, np.array(points2D), np.array(points3D)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", default="build", help="CMake build folder (obscura_bench, python/obscura*.so)")
    parser.add_argument("--repetitions", type=int, default=3, help="repetitions of each measurement (median)")
    args = parser.parse_args()
    build = pathlib.Path(args.build)
    sys.path.insert(0, str(build / "python"))
    import obscura

    cpp_p3p, cpp_ransac = cpp_times(build / "obscura_bench", args.repetitions)

    rng = np.random.default_rng(3)
    instances = p3p_instances(rng)
    state = {"k": 0}

    def one_p3p():
        bearings, points = instances[state["k"] % len(instances)]
        state["k"] += 1
        obscura.p3p(bearings, points)

    calls = 20000
    py_p3p = min(timeit.repeat(one_p3p, number=calls, repeat=args.repetitions)) / calls

    camera, points2D, points3D = absolute_pose_problem(obscura, np.random.default_rng(4))
    options = obscura.RansacOptions()

    def one_ransac():
        options.seed += 1
        estimate = obscura.estimate_absolute_pose(camera, points2D, points3D, ransac=options)
        assert estimate.success, estimate.failure_reason

    calls = 50
    py_ransac = sorted(timeit.repeat(one_ransac, number=calls, repeat=args.repetitions))[args.repetitions // 2] / calls

    print(f"{'call':<26}{'C++ (Google Benchmark)':>24}{'Python':>14}{'ratio':>9}")
    print(f"{'p3p':<26}{cpp_p3p * 1e6:>21.2f} us{py_p3p * 1e6:>11.2f} us{py_p3p / cpp_p3p:>9.1f}")
    print(f"{'estimate_absolute_pose':<26}{cpp_ransac * 1e3:>21.2f} ms{py_ransac * 1e3:>11.2f} ms"
          f"{py_ransac / cpp_ransac:>9.2f}")
    print(f"p3p per-call overhead: {(py_p3p - cpp_p3p) * 1e6:.2f} us "
          f"(array conversion, up to 4 Rigid3d results)")


if __name__ == "__main__":
    main()
