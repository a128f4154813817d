#!/bin/sh
# Whole-process timings at real size (README, "Real-size environments"): a procedural 4096x2048
# HDR sky, `ambit ambient fit` of every model, `ambit render` of a cubemap scene from it on the
# GPU and with --reference, and their comparison. Release build; each process must take <= 2 s.
set -e
cd "$(dirname "$0")/.."
cargo test --release --test gpu -- --ignored --nocapture environment_scale::real_size_whole_process_timings
