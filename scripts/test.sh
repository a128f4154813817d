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
cargo test --all-targets "$@"
# Doctests (not part of --all-targets) and the API docs, warnings as errors: every public
# item of the embedding API is documented (measured: ~3 s and ~57 s on a clean doc build).
cargo test --doc
RUSTDOCFLAGS="${RUSTDOCFLAGS:-} -D warnings" cargo doc --no-deps
