#!/usr/bin/env bash
# The soak (issue 22), on demand: what a long-running host or a big suite holds.
#   scripts/soak.sh [FRAMES] [SCENES...]     default: 10000 frames; suites of 30, 300, 1000 scenes
# 1. FRAMES frames of one scene through one Renderer (the test `frames_of_one_scene_hold_flat`,
#    which checks live Vulkan objects, allocator bytes and the resident set every 100 frames).
# 2. `ambit regress` on suites of distinct small scenes (sizes, tessellations, colours and
#    ambient models vary): peak resident set and time of `--update`, then of a judged run.
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-10000}
[ $# -gt 0 ] && shift
if [ $# -gt 0 ]; then counts=("$@"); else counts=(30 300 1000); fi
export AMBIT_VALIDATION=${AMBIT_VALIDATION:-require}
cargo build --quiet --features cli --bin ambit
echo "soak: $frames frames of one scene" >&2
AMBIT_SOAK_FRAMES=$frames cargo test --quiet --features test-support --test gpu \
  frames_of_one_scene_hold_flat -- --nocapture 2>&1 | grep -E "frames:|resident set|test result"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
models=(constant hemispheric six_direction)
for n in "${counts[@]}"; do
  suite=$work/suite-$n
  mkdir -p "$suite"
  for ((k = 0; k < n; k++)); do
    w=$((8 + k * 7 % 33)); h=$((8 + k * 5 % 23)); seg=$((6 + k % 29)); rings=$((4 + k * 3 % 15))
    model=${models[$((k % 3))]}
    case $model in
      constant) amb='color = [0.1, 0.1, 0.1]' ;;
      hemispheric) amb='sky = [0.2, 0.25, 0.3]
ground = [0.1, 0.08, 0.05]' ;;
      six_direction) amb='preset = "lecture"' ;;
    esac
    cat >"$suite/s$(printf %04d "$k").toml" <<TOML
[output]
width = $w
height = $h
[camera]
projection = "perspective"
position = [0.0, 1.2, 4.0]
target = [0.0, 0.5, 0.0]
fov_y_degrees = 40.0
[[objects]]
mesh = "plane"
scale = 3.0
[[objects]]
mesh = "sphere"
segments = $seg
rings = $rings
translation = [0.0, 0.6, 0.0]
scale = 0.6
[objects.material]
diffuse = [0.$((k % 10)), 0.5, 0.3]
[[lights]]
type = "directional"
color = [0.9, 0.9, 0.9]
direction = [-0.4, 1.0, 0.5]
[ambient]
model = "$model"
$amb
TOML
  done
  for mode in --update judge; do
    args=(regress "$suite" --jobs 1)
    [ "$mode" = --update ] && args+=(--update)
    /usr/bin/time -f "%M %e" -o "$work/time" target/debug/ambit "${args[@]}" >/dev/null
    read -r kib secs <"$work/time"
    printf 'regress %5d scenes %-8s peak RSS %6.1f MB  %6.1f s\n' "$n" "$mode" "$(awk "BEGIN { print $kib / 1024 }")" "$secs"
  done
done
