#!/usr/bin/env bash
# The lints CI runs after the tests: formatting, clippy (warnings as errors) and the API docs
# (warnings as errors: broken intra-doc links, missing docs of the embedding API).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --check
cargo clippy --all-targets --features test-support -- -D warnings
RUSTDOCFLAGS="${RUSTDOCFLAGS:-} -D warnings" cargo doc --no-deps
# The fuzz targets (their own workspace) still compile against the library: a change of API
# that breaks them fails here, not weeks later in scripts/fuzz.sh. Type-checked only (the
# instrumented build and the runs are scripts/fuzz.sh's).
cargo check --quiet --manifest-path fuzz/Cargo.toml --target-dir target --bins
