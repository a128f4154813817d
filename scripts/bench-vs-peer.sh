#!/usr/bin/env bash
# Side-by-side benchmark of ambit against the wgpu peer (../shared/peers/wgpu-bench) on the
# sphere-grid scene, alternating the two programs pair by pair so that machine drift hits both:
#   steady frame:  `ambit bench sphere_grid.toml` (specialized; the floor variant interleaved
#                  in the same run gives specialized / floor) vs `wgpu-bench` (30 frames
#                  after 5 warm-up; neither side reads back inside its frame)
#   time to PNG:   `ambit render sphere_grid.toml` vs `wgpu-bench --frames 1 --warmup 0`,
#                  whole process, wall clock, with peak resident memory (/usr/bin/time)
# Prints both medians, every pair's ratio (ambit / peer) and their median.
#   scripts/bench-vs-peer.sh [PAIRS]        (default 5 pairs; AMBIT_PEER_DIR overrides the peer;
#   AMBIT_BIN=path/to/ambit uses that binary instead of building and running the release one)
set -euo pipefail
cd "$(dirname "$0")/.."
pairs="${1:-5}"
peer_src="${AMBIT_PEER_DIR:-../shared/peers/wgpu-bench}"
scene=samples/scenes/sphere_grid.toml
[ -d "$peer_src" ] || { echo "peer not found at $peer_src (set AMBIT_PEER_DIR)" >&2; exit 1; }
[ -x /usr/bin/time ] || { echo "/usr/bin/time is missing (apt-get install time)" >&2; exit 1; }

if [ -n "${AMBIT_BIN:-}" ]; then
  ambit=$AMBIT_BIN
  echo "building the peer (out of tree, target/peer); ambit is $ambit..." >&2
else
  echo "building ambit (release) and the peer (out of tree, target/peer)..." >&2
  cargo build --release --quiet
  ambit=target/release/ambit
fi
cargo build --release --quiet --locked --manifest-path "$peer_src/Cargo.toml" --target-dir target/peer
peer=target/peer/release/wgpu-bench

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# Both programs run with the validation layer off and the same loader environment.
export AMBIT_VALIDATION=off

run_ambit_steady() { "$ambit" bench "$scene" --frames 30 --warmup 5 --variant specialized,floor --json "$tmp/a$1.json" >/dev/null 2>&1; }
run_peer_steady() { "$peer" --frames 30 --warmup 5 --out "$tmp/p$1.png" --json "$tmp/p$1.json" >/dev/null 2>&1; }
# Whole process to PNG: wall seconds and peak RSS (KiB) from /usr/bin/time.
run_ambit_png() { /usr/bin/time -f "%e %M" -o "$tmp/at$1" "$ambit" render "$scene" --out "$tmp/a$1.png" >/dev/null 2>&1; }
run_peer_png() { /usr/bin/time -f "%e %M" -o "$tmp/pt$1" "$peer" --frames 1 --warmup 0 --out "$tmp/q$1.png" >/dev/null 2>&1; }

for i in $(seq 1 "$pairs"); do
  echo "pair $i/$pairs" >&2
  if (( i % 2 )); then
    run_ambit_steady "$i"; run_peer_steady "$i"; run_ambit_png "$i"; run_peer_png "$i"
  else
    run_peer_steady "$i"; run_ambit_steady "$i"; run_peer_png "$i"; run_ambit_png "$i"
  fi
done

python3 - "$tmp" "$pairs" <<'PY'
import json, statistics, sys
d, n = sys.argv[1], int(sys.argv[2])
med = statistics.median
a_frame, p_frame, a_png, p_png, a_rss, p_rss, a_spec_floor = [], [], [], [], [], [], []
for i in range(1, n + 1):
    results = json.load(open(f"{d}/a{i}.json"))["results"]
    a = next(r for r in results if r["fragment_variant"] != "floor")
    fl = next(r for r in results if r["fragment_variant"] == "floor")
    a_spec_floor.append(a["frame_ms_median"] / fl["frame_ms_median"])
    p = json.load(open(f"{d}/p{i}.json"))
    a_frame.append(a["frame_ms_median"]); p_frame.append(p["frame_ms_median"])
    at = open(f"{d}/at{i}").read().split(); pt = open(f"{d}/pt{i}").read().split()
    a_png.append(float(at[0]) * 1e3); p_png.append(float(pt[0]) * 1e3)
    a_rss.append(int(at[1]) / 1024); p_rss.append(int(pt[1]) / 1024)
def row(name, a, p, unit):
    ratios = [x / y for x, y in zip(a, p)]
    print(f"{name:<28} ambit {med(a):8.1f} {unit}   peer {med(p):8.1f} {unit}   "
          f"ratio (median of {len(ratios)} pairs) {med(ratios):.3f}  "
          f"[{min(ratios):.3f}-{max(ratios):.3f}]")
    print(f"{'':<28} pairs (ambit / peer {unit}): " +
          ", ".join(f"{x:.1f}/{y:.1f}={x / y:.2f}" for x, y in zip(a, p)))
print(f"sphere-grid 1920x1080, {n} interleaved pairs; ambit's bench: specialized / floor "
      f"{med(a_spec_floor):.2f} (median of {n} runs: "
      + ", ".join(f"{x:.2f}" for x in a_spec_floor) + ")")
row("steady frame (median)", a_frame, p_frame, "ms")
row("time to PNG, whole process", a_png, p_png, "ms")
row("peak resident memory", a_rss, p_rss, "MiB")
PY
