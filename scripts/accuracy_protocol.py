#!/usr/bin/env python3
"""The accuracy protocol of issue 19: every scene, several RANSAC seeds, each private scheme
against the originals with the same solver and seed.

Usage: scripts/accuracy_protocol.py OUT [--scenes fountain-P11 herzjesu-P25 lund]
           [--schemes original segment segment-text (default) segment-xfeat segment-text-xfeat]
           [--solvers e5p1 lt e5p1+lt]
           [--seeds 0 1 2] [--jobs N] [--threads N] [--summarize-only]

Maps are built once per scene and scheme (OUT/maps) and reused by every solver and seed;
each run writes OUT/SCENE/SCHEME/SOLVER/seedK (eval's outputs). The summary (OUT/summary.md
and OUT/summary.json) gives, per scene, scheme and solver, the recall per seed, its ratio
to the originals' recall with the same solver and seed, the median position error and its
ratio, the share of queries localized by either pure solver that the combined
`e5p1+lt` localizes, and the share of queries whose matches a pose stage can work with at
all (eval's matching.json: some reference holds min_inliers matches that agree with the
true poses beyond chance). Where that share is below the fine bar times the originals'
recall, no pose stage can meet the bar on that scene: the summary marks it "out of reach".
It also gives the share of true camera centres inside the 95 % ellipsoid of the poses'
covariances (eval's uncertainty.json; 0.95 when they are calibrated).

Lund has COLMAP pseudo ground truth in arbitrary units: its thresholds are the Strecha
ones (metres) scaled by the ratio of the median distance between neighbouring cameras
(Lund 0.336 units, fountain-P11 1.628 m and herzjesu-P25 1.059 m, mean 1.34 m), fixed
before any Lund result was looked at.

Only the standard library is used, so any python3 runs it.
"""

import argparse
import json
import math
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
STRECHA_THRESHOLDS = "0.05,1;0.25,2;1,5"
LUND_SCALE = 0.336 / 1.34
SCENES = {
    "fountain-P11": ("strecha/fountain-P11", STRECHA_THRESHOLDS),
    "herzjesu-P25": ("strecha/herzjesu-P25", STRECHA_THRESHOLDS),
    "lund": ("lund", ";".join(f"{0.05 * LUND_SCALE * k:.4f},{d}" for k, d in ((1, 1), (5, 2), (20, 5)))),
}
SCHEMES = {
    "original": ["--obfuscation", "original"],
    "segment": ["--obfuscation", "segment"],
    "segment-text": ["--obfuscation", "segment", "--set", "text-filter=1"],
    "segment-xfeat": ["--obfuscation", "segment", "--features", "xfeat"],
    "segment-text-xfeat": ["--obfuscation", "segment", "--set", "text-filter=1", "--features", "xfeat"],
}
# The bars of issue 19, as shares of the originals' recall.
BARS = {"fine": 0.90, "coarse": 0.95}


def run_eval(binary, data, out, scene, scheme, solver, seed, jobs, threads):
    folder, thresholds = SCENES[scene]
    run_dir = out / scene / scheme / solver / f"seed{seed}"
    if (run_dir / "metrics.json").exists():
        return run_dir
    maps = out / "maps"
    maps.mkdir(parents=True, exist_ok=True)
    command = [str(binary), "eval", "--images", str(data / folder / "images"), "--model", str(data / folder / "sparse"),
               *SCHEMES[scheme], "--solver", solver, "--ransac-seed", str(seed), "--thresholds", thresholds,
               "--jobs", str(jobs), "--quiet", "--map", str(maps / f"{scene}-{scheme}.obscura"), "--out", str(run_dir)]
    if threads:
        command += ["--threads", str(threads)]
    print(" ".join(command), flush=True)
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return run_dir


def read_run(run_dir):
    metrics = json.loads((run_dir / "metrics.json").read_text())
    per_query = {q["name"]: q for q in metrics["per_query"]}
    return {
        "recall": list(metrics["recall"].values()),
        "localized": {name for name, q in per_query.items() if q["localized"]},
        "median_position": metrics["median_position_error_m"],
        "queries": metrics["queries"],
        "matchable_share": read_matchable_share(run_dir),
        "within_95_ellipsoid": read_within_95_ellipsoid(run_dir),
    }


def read_matchable_share(run_dir):
    matching = run_dir / "matching.json"
    return json.loads(matching.read_text())["matchable_share"] if matching.exists() else None


def read_within_95_ellipsoid(run_dir):
    uncertainty = run_dir / "uncertainty.json"
    return json.loads(uncertainty.read_text())["within_95_ellipsoid"] if uncertainty.exists() else None


def ratio(value, reference):
    if value is None or reference is None:
        return None
    if reference == 0:
        return None if value == 0 else math.inf
    return value / reference


def summarize(out, scenes, schemes, solvers, seeds):
    rows, table = [], ["| scene | scheme | solver | seed | recall fine / coarse | of originals' | median pos. (x originals') | matchable | in 95 % ellipsoid | bars |",
                       "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for scene in scenes:
        for scheme in schemes:
            for solver in solvers:
                for seed in seeds:
                    run_dir = out / scene / scheme / solver / f"seed{seed}"
                    base_dir = out / scene / "original" / solver / f"seed{seed}"
                    if not (run_dir / "metrics.json").exists():
                        continue
                    run = read_run(run_dir)
                    base = read_run(base_dir) if (base_dir / "metrics.json").exists() else None
                    fine = ratio(run["recall"][0], base["recall"][0]) if base else None
                    coarse = ratio(run["recall"][1], base["recall"][1]) if base else None
                    position = ratio(run["median_position"], base["median_position"]) if base else None
                    meets = None if fine is None or coarse is None else (fine >= BARS["fine"] and coarse >= BARS["coarse"])
                    matchable = run["matchable_share"]
                    reachable = (None if matchable is None or base is None
                                 else matchable >= BARS["fine"] * base["recall"][0])
                    row = {"scene": scene, "scheme": scheme, "solver": solver, "seed": seed, "recall": run["recall"],
                           "share_of_original": [fine, coarse], "median_position": run["median_position"],
                           "median_position_ratio": position, "meets_bars": meets, "matchable_share": matchable,
                           "fine_bar_reachable": reachable, "within_95_ellipsoid": run["within_95_ellipsoid"]}
                    if solver == "e5p1+lt":
                        either = set()
                        for pure in ("e5p1", "lt"):
                            pure_dir = out / scene / scheme / pure / f"seed{seed}"
                            if (pure_dir / "metrics.json").exists():
                                either |= read_run(pure_dir)["localized"]
                        row["localized_of_either"] = [len(either & run["localized"]), len(either)]
                    rows.append(row)
                    fmt = lambda v: "-" if v is None else f"{v:.2f}"
                    table.append(
                        f"| {scene} | {scheme} | {solver} | {seed} | {run['recall'][0]:.3f} / {run['recall'][1]:.3f} | "
                        f"{fmt(fine)} / {fmt(coarse)} | "
                        f"{'inf' if run['median_position'] is None else format(run['median_position'], '.3f')} "
                        f"({fmt(position)}) | {fmt(matchable)} | {fmt(run['within_95_ellipsoid'])} | "
                        f"{'-' if meets is None else ('met' if meets else ('not met, out of reach' if reachable is False else 'not met'))} |")
    (out / "summary.json").write_text(json.dumps(rows, indent=2) + "\n")
    (out / "summary.md").write_text("\n".join(table) + "\n")
    print("\n".join(table))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument("--scenes", nargs="+", default=list(SCENES), choices=list(SCENES))
    parser.add_argument("--schemes", nargs="+", default=["original", "segment", "segment-text"], choices=list(SCHEMES))
    parser.add_argument("--solvers", nargs="+", default=["e5p1", "lt", "e5p1+lt"], choices=["e5p1", "lt", "e5p1+lt"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--threads", type=int, default=0, help="eval --threads (0: eval's default)")
    parser.add_argument("--binary", type=pathlib.Path, default=ROOT / "build" / "obscura")
    parser.add_argument("--data", type=pathlib.Path, default=pathlib.Path(os.environ.get("OBSCURA_DATA", ROOT.parent / "shared" / "data")))
    parser.add_argument("--summarize-only", action="store_true")
    args = parser.parse_args()
    if not args.summarize_only:
        for scene in args.scenes:
            if not (args.data / SCENES[scene][0] / "images").is_dir():
                sys.exit(f"accuracy_protocol: {args.data / SCENES[scene][0]} not found (set OBSCURA_DATA or --data)")
        schemes = ["original"] + [s for s in args.schemes if s != "original"]
        for scene in args.scenes:
            for scheme in schemes:
                for solver in args.solvers:
                    for seed in args.seeds:
                        run_eval(args.binary, args.data, args.out, scene, scheme, solver, seed, args.jobs, args.threads)
    summarize(args.out, args.scenes, args.schemes, args.solvers, args.seeds)


if __name__ == "__main__":
    main()
