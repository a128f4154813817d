#!/usr/bin/env bash
# Runs the whole test suite with the Vulkan validation layer required.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
export AMBIT_VALIDATION=require
# A clean CI build gains nothing from incremental compilation, only its overhead.
# Nor from line tables: a failed assertion names its file and line without them (they only
# serve backtraces), and the crate's dozen binaries link faster without.
if [ "${CI:-}" = "true" ]; then
  export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"
  export CARGO_PROFILE_DEV_DEBUG="${CARGO_PROFILE_DEV_DEBUG:-false}"
fi
# Every test target: the library's unit tests, tests/{cpu,gpu,cli} (which build the `ambit`
# binary they run) and the samples. Not `--all-targets`, which would also build a test harness
# of the binary, whose tests are compiled into tests/cli (Cargo.toml, `[[bin]] test = false`).
cargo test --tests --examples --features test-support "$@"
# Doctests (not part of --all-targets). The API docs are built by scripts/lint.sh, with fmt
# and clippy: a clean `cargo doc` checks every dependency again (~2.5 min).
cargo test --doc --features test-support
