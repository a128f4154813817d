#!/usr/bin/env bash
# Where llvmpipe spends a frame, down to the instructions of the compiled fragment shader.
#
# Runs `ambit bench SCENE --variant VARIANT` long enough to sample, records it with `perf`
# (cpu-clock, every thread), and writes to OUT/:
#   threads.txt  the share of samples by thread and code: on lavapipe the main thread runs
#                the vertex shader, triangle setup and binning, and the `llvmpipe-N` threads
#                rasterize: their "[JIT]" samples are the compiled fragment shader (and the
#                colour store it is compiled with), their libvulkan_lvp.so samples the
#                rasterizer itself
#   shader.ann   the hottest JIT code region (the fragment shader), disassembled, each
#                instruction prefixed with its sample count; a shader's 8-lane loop, its
#                divisions and its per-lane gathers show up as the hot spots
#   summary.txt  the region's sample total and its instruction count
# The code is read out of the running process with gdb (perf has no symbols for JIT code).
# Samples land on the instruction after the one that stalls, so read the counts as where the
# pipeline waited. Needs perf, gdb and objdump; perf_event_paranoid <= 1 or root.
#   scripts/profile-shader.sh [-v VARIANT] [-s SECONDS] [-o OUT] [SCENE]
#   (default: specialized, 4 s, target/profile-shader, samples/scenes/sphere_grid.toml;
#   AMBIT_BIN=path/to/ambit profiles that binary instead of the release build)
set -euo pipefail
cd "$(dirname "$0")/.."
variant=specialized seconds=4 out=target/profile-shader
while getopts "v:s:o:" opt; do
  case $opt in
    v) variant=$OPTARG ;;
    s) seconds=$OPTARG ;;
    o) out=$OPTARG ;;
    *) echo "usage: $0 [-v VARIANT] [-s SECONDS] [-o OUT] [SCENE]" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
scene=${1:-samples/scenes/sphere_grid.toml}
[ -f "$scene" ] || { echo "$scene: no such scene file" >&2; exit 2; }
for tool in perf gdb objdump python3; do
  command -v "$tool" >/dev/null || { echo "$tool is missing (apt-get install linux-perf gdb binutils python3)" >&2; exit 2; }
done
if [ "$(id -u)" != 0 ] && [ "$(cat /proc/sys/kernel/perf_event_paranoid)" -gt 1 ]; then
  echo "perf may not record other threads: run as root or set kernel.perf_event_paranoid <= 1" >&2
  exit 2
fi
if [ -n "${AMBIT_BIN:-}" ]; then
  ambit=$AMBIT_BIN
else
  echo "building ambit (release)..." >&2
  cargo build --release --quiet
  ambit=target/release/ambit
fi
mkdir -p "$out"
tmp=$(mktemp -d)
bench_pid=
cleanup() {
  [ -n "$bench_pid" ] && kill "$bench_pid" 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT

# Far more frames than the sampling window needs; the bench is stopped once sampled.
AMBIT_VALIDATION=off "$ambit" bench "$scene" --frames 100000 --warmup 5 --variant "$variant" \
  --json "$tmp/bench.json" >"$tmp/bench.out" 2>&1 &
bench_pid=$!
# Past start-up (device, pipelines, upload) and into steady frames.
sleep 4
kill -0 "$bench_pid" 2>/dev/null || { echo "the bench exited early:" >&2; cat "$tmp/bench.out" >&2; exit 1; }
echo "sampling $variant on $scene for $seconds s..." >&2
perf record -F 4000 -p "$bench_pid" -o "$tmp/perf.data" -- sleep "$seconds" >/dev/null 2>&1
perf report -i "$tmp/perf.data" --no-children --sort comm,dso --stdio -g none 2>/dev/null \
  | grep '%' | grep -v '^#' >"$out/threads.txt"
perf script -i "$tmp/perf.data" -F comm,ip,dso 2>/dev/null >"$tmp/samples.txt"

# The executable anonymous mappings (JIT code) of the running process, and the one holding
# the rasterizer threads' hottest JIT address.
grep -E ' r-xp | rwxp ' "/proc/$bench_pid/maps" | awk '$6 == "" { print $1 }' >"$tmp/maps.txt"
region=$(python3 - "$tmp/samples.txt" "$tmp/maps.txt" <<'PY'
import collections, sys
maps = [tuple(int(x, 16) for x in line.split("-")) for line in open(sys.argv[2]) if line.strip()]
hits = collections.Counter()
for line in open(sys.argv[1]):
    parts = line.split()
    if len(parts) >= 3 and parts[0].startswith("llvmpipe"):
        ip = int(parts[1], 16)
        for lo, hi in maps:
            if lo <= ip < hi:
                hits[(lo, hi)] += 1
if not hits:
    sys.exit("no rasterizer-thread samples fell in JIT code")
lo, hi = hits.most_common(1)[0][0]
print(f"{lo:x} {hi:x}")
PY
)
read -r lo hi <<<"$region"
gdb -p "$bench_pid" -batch -ex "dump binary memory $tmp/code.bin 0x$lo 0x$hi" >/dev/null 2>&1
kill "$bench_pid" 2>/dev/null || true
wait "$bench_pid" 2>/dev/null || true
bench_pid=
[ -s "$tmp/code.bin" ] || { echo "gdb could not read the code region $lo-$hi" >&2; exit 1; }
objdump -D -b binary -m i386:x86-64 --adjust-vma="0x$lo" "$tmp/code.bin" >"$tmp/code.asm"

python3 - "$tmp/samples.txt" "$tmp/code.asm" "$lo" "$hi" "$out" <<'PY'
import collections, sys
samples, asm, lo, hi, out = sys.argv[1], sys.argv[2], int(sys.argv[3], 16), int(sys.argv[4], 16), sys.argv[5]
counts = collections.Counter()
for line in open(samples):
    parts = line.split()
    if len(parts) >= 2:
        ip = int(parts[1], 16)
        if lo <= ip < hi:
            counts[ip] += 1
lines, instructions = [], 0
for line in open(asm):
    line = line.rstrip("\n")
    head = line.split(":")[0].strip()
    try:
        address = int(head, 16)
    except ValueError:
        lines.append(" " * 7 + line)
        continue
    if "\t" in line and len(line.split("\t")) > 2:
        instructions += 1
    lines.append(f"{counts.get(address, 0):6d} {line}")
open(f"{out}/shader.ann", "w").write("\n".join(lines) + "\n")
total = sum(counts.values())
with open(f"{out}/summary.txt", "w") as f:
    f.write(f"JIT region {lo:x}-{hi:x}: {total} samples over {instructions} instructions\n")
    for ip, n in counts.most_common(10):
        f.write(f"  {ip:x}: {n} samples ({100 * n / max(total, 1):.1f} %)\n")
PY
cat "$out/summary.txt"
echo "wrote $out/threads.txt, $out/shader.ann, $out/summary.txt" >&2
