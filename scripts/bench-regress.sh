#!/usr/bin/env bash
# Bench (not a test): times `ambit regress` on a generated suite of 100 scenes at 320x240
# (variations of the sample scenes: spheres, cubes, planes; every analytic ambient model and
# all three light types). Goldens are made first with --update, then the timed run compares
# against them. Usage: scripts/bench-regress.sh [SCENES] [-- extra regress flags]
# Target: <= 30 s on 2 cores (lavapipe). Prints the wall time of the whole command.
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-100}
shift || true
[ "${1:-}" = "--" ] && shift
# AMBIT_BIN=target/debug/ambit times another build of the binary.
bin=${AMBIT_BIN:-target/release/ambit}
[ -z "${AMBIT_BIN:-}" ] && cargo build --release --quiet
dir=$(mktemp -d "${TMPDIR:-/tmp}/ambit-bench-XXXXXX")
trap 'rm -rf "$dir"' EXIT
models=(none constant hemispheric sh4 sh9 six_direction)
for ((k = 0; k < n; k++)); do
  m=${models[$((k % ${#models[@]}))]}
  case $m in
    none) amb='model = "none"' ;;
    constant) amb=$'model = "constant"\ncolor = [0.1, 0.1, 0.12]' ;;
    hemispheric) amb=$'model = "hemispheric"\nsky = [0.2, 0.25, 0.3]\nground = [0.1, 0.08, 0.05]' ;;
    sh4) amb=$'model = "sh4"\ncoefficients = [[0.3,0.3,0.35],[0.02,0.0,0.0],[0.1,0.1,0.12],[0.0,0.01,0.0]]' ;;
    sh9) amb=$'model = "sh9"\ncoefficients = [[0.3,0.3,0.35],[0.02,0.0,0.0],[0.1,0.1,0.12],[0.0,0.01,0.0],[0.01,0.0,0.0],[0.0,0.0,0.01],[0.0,0.01,0.0],[0.02,0.02,0.0],[-0.01,-0.01,-0.01]]' ;;
    six_direction) amb='preset = "lecture"
model = "six_direction"' ;;
  esac
  x=$(awk "BEGIN { print ($k % 7) * 0.3 - 0.9 }")
  r=$(awk "BEGIN { print ($k * 37 % 10) / 10 }")
  g=$(awk "BEGIN { print ($k * 53 % 10) / 10 }")
  cat > "$dir/scene$(printf %03d "$k").toml" <<TOML
[output]
width = 320
height = 240
background = [0.02, 0.02, 0.03]
[camera]
projection = "perspective"
position = [0.0, 1.6, 5.0]
target = [0.0, 0.6, 0.0]
fov_y_degrees = 40.0
[[objects]]
mesh = "plane"
scale = 4.0
[[objects]]
mesh = "sphere"
translation = [$x, 0.8, 0.0]
scale = 0.8
[objects.material]
diffuse = [$r, $g, 0.4]
specular = [0.5, 0.5, 0.5]
shininess = 32.0
[[objects]]
mesh = "cube"
translation = [1.2, 0.4, 0.5]
rotation_degrees = [0.0, $((k * 7 % 90)), 0.0]
scale = 0.4
[objects.material]
diffuse = [0.3, 0.5, 0.8]
[[lights]]
type = "directional"
color = [0.8, 0.8, 0.75]
direction = [-0.5, 1.0, 0.6]
[[lights]]
type = "point"
color = [0.4, 0.4, 0.5]
position = [2.0, 2.5, 2.0]
distance = 3.0
[[lights]]
type = "spot"
color = [0.6, 0.5, 0.4]
position = [0.0, 3.0, 1.0]
direction = [0.0, -1.0, -0.2]
cone_inner = 20.0
cone_outer = 30.0
[ambient]
$amb
TOML
done
echo "generated $n scenes at 320x240 in $dir"
"$bin" regress "$dir" --update "$@" | tail -2
start=$(date +%s.%N)
"$bin" regress "$dir" "$@" | tail -1
end=$(date +%s.%N)
awk "BEGIN { printf \"ambit regress, %d scenes at 320x240: %.1f s wall\n\", $n, $end - $start }"
