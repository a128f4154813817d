#!/usr/bin/env bash
# Runs the whole test suite with the Vulkan validation layer required.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
export AMBIT_VALIDATION=require
# A clean CI build gains nothing from incremental compilation, only its overhead.
if [ "${CI:-}" = "true" ]; then
  export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"
fi
cargo test --all-targets --features test-support "$@"
# Doctests (not part of --all-targets). The API docs are built by scripts/lint.sh, with fmt
# and clippy: a clean `cargo doc` checks every dependency again (~2.5 min).
cargo test --doc --features test-support
