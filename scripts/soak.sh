#!/usr/bin/env bash
# Soak test of `obscura serve` (issue 18): a small canny map of fountain-P11 at 1/4 size,
# `obscura client bench` at --concurrency 8 for SECONDS with a share of malformed
# requests (truncated, wrong scheme, oversized, slow senders, compressed, no length,
# bad JSON, chunked), then a connection flood beyond --queue that must be answered 503.
# Prints requests, statuses, p50/p99 and the server's resident memory at start and end.
#
#   scripts/soak.sh [SECONDS]      (default 600; env OBSCURA, DATA, MODELS, CONCURRENCY)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
obscura=${OBSCURA:-$root/build/obscura}
data=${DATA:-$root/../shared/data}
models=${MODELS:-$root/../shared/models}
seconds=${1:-600}
concurrency=${CONCURRENCY:-8}
scene=$data/strecha/fountain-P11
[[ -x $obscura ]] || { echo "soak: no $obscura (build the obscura target first)" >&2; exit 1; }
[[ -d $scene ]] || { echo "soak: no $scene" >&2; exit 1; }

work=$(mktemp -d)
server_pid=
cleanup() {
  [[ -n $server_pid ]] && kill "$server_pid" 2>/dev/null && wait "$server_pid" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT

# References 0002-0007 without 0005, the query 0005, all at 1/4 size (Debian's python3-opencv).
/usr/bin/python3 - "$scene" "$work" <<'PY'
import os, sys, cv2
scene, work = sys.argv[1:]
scale, references, query = 0.25, ["0002.jpg", "0003.jpg", "0004.jpg", "0006.jpg", "0007.jpg"], "0005.jpg"
os.makedirs(f"{work}/images"); os.makedirs(f"{work}/model")
cameras = {}
for line in open(f"{scene}/sparse/cameras.txt"):
    if line.startswith("#") or not line.strip(): continue
    f = line.split()
    w, h = round(int(f[2]) * scale), round(int(f[3]) * scale)
    cameras[f[0]] = [f[0], f[1], str(w), str(h)] + [repr(float(p) * scale) for p in f[4:]]
lines = [l for l in open(f"{scene}/sparse/images.txt") if not l.startswith("#")]
kept = []
for header in lines[0::2]:
    f = header.split()
    if f[9] in references: kept.append(header.rstrip("\n") + "\n\n")
    if f[9] in references + [query]:
        image = cv2.imread(f"{scene}/images/{f[9]}")
        image = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        cv2.imwrite(f"{work}/images/{f[9]}" if f[9] != query else f"{work}/query.png", image)
    if f[9] == query: open(f"{work}/query_camera.txt", "w").write(" ".join(cameras[f[8]][1:]))
used = {l.split()[8] for l in kept}
open(f"{work}/model/cameras.txt", "w").write("".join(" ".join(c) + "\n" for k, c in cameras.items() if k in used))
open(f"{work}/model/images.txt", "w").write("".join(kept))
open(f"{work}/model/points3D.txt", "w").write("")
PY

common=("$obscura" --quiet --models-dir "$models")
"${common[@]}" map build --images "$work/images" --model "$work/model" --obfuscation canny \
  --feature-set max_keypoints=2000 --retrieval-set clusters=8 --out "$work/map.obscura"

"${common[@]}" serve --map "$work/map.obscura" --port 0 --threads 2 --queue 8 --read-timeout 2 \
  --max-request-bytes 4000000 >"$work/serve.out" 2>&1 &
server_pid=$!
for _ in $(seq 600); do grep -q listening "$work/serve.out" && break; sleep 0.1; done
port=$(sed -n 's/.*:\([0-9]*\) (.*/\1/p' "$work/serve.out" | head -1)
[[ -n $port ]] || { echo "soak: the server did not start:" >&2; cat "$work/serve.out" >&2; exit 1; }
rss() { awk '/VmRSS/ {print $2 / 1024}' "/proc/$server_pid/status"; }

bench=("${common[@]}" client bench --server "http://127.0.0.1:$port" --image "$work/query.png"
       --camera "$(cat "$work/query_camera.txt")" --timeout 30)
"${bench[@]}" --concurrency 2 --duration 5 >/dev/null || true  # warm-up
rss_start=$(rss)
status=0
"${bench[@]}" --concurrency "$concurrency" --duration "$seconds" --malformed 0.3 --seed 1 >"$work/soak.json" || status=$?
rss_end=$(rss)
"${bench[@]}" --concurrency 64 --duration 20 --overload-ok >"$work/flood.json" || status=$?
rss_flood=$(rss)
alive=no
kill -0 "$server_pid" 2>/dev/null && alive=yes

/usr/bin/python3 - "$work/soak.json" "$work/flood.json" "$rss_start" "$rss_end" "$rss_flood" "$alive" <<'PY'
import json, sys
soak, flood = (json.load(open(p)) for p in sys.argv[1:3])
rss_start, rss_end, rss_flood = (float(v) for v in sys.argv[3:6])
print(f"soak: {soak['seconds']:.0f} s at concurrency {soak['concurrency']}")
total = sum(soak["statuses"].values())
print(f"  requests {total} (valid answered 200: {soak['requests']}), unexpected statuses {soak['errors']}")
for kind, counts in sorted(soak["statuses_by_kind"].items()):
    print(f"  {kind:13s} " + ", ".join(f"{s}: {n}" for s, n in sorted(counts.items())))
lat = soak["latency_ms"]
print(f"  latency of valid queries: p50 {lat['p50']:.1f} ms, p99 {lat['p99']:.1f} ms, max {lat['max']:.1f} ms")
print(f"  server RSS: start {rss_start:.1f} MiB, end {rss_end:.1f} MiB")
print(f"flood: {flood['seconds']:.0f} s at concurrency {flood['concurrency']}: statuses "
      + ", ".join(f"{s}: {n}" for s, n in sorted(flood["statuses"].items()))
      + f"; unexpected {flood['errors']}; RSS after {rss_flood:.1f} MiB")
print(f"server alive at the end: {sys.argv[6]}")
PY
[[ $alive == yes ]] || status=1
exit "$status"
