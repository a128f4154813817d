#!/usr/bin/env bash
# The main job: renders the built-in default scene on the Vulkan device (lavapipe when no GPU)
# to frame.png (and frame.exr). Extra arguments go to `ambit render`.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh render
cargo run --release --quiet -- render --out frame.png --exr frame.exr "$@"
