#!/usr/bin/env bash
# The lints CI runs after the tests: formatting, clippy (warnings as errors) and the API docs
# (warnings as errors: broken intra-doc links, missing docs of the embedding API), then a short
# run of every fuzz target.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --check
cargo clippy --all-targets --features test-support -- -D warnings
RUSTDOCFLAGS="${RUSTDOCFLAGS:-} -D warnings" cargo doc --no-deps
# The fuzz targets (their own workspace) still build against the library and run: a change
# that breaks them fails here, not weeks later in scripts/fuzz.sh. Each target runs 6 s on its
# seeds (an unoptimised instrumented build; the long runs are scripts/fuzz.sh's).
scripts/fuzz.sh --smoke all 6
