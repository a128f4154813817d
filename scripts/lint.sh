#!/usr/bin/env bash
# The lints CI runs after the tests: formatting, clippy (warnings as errors) and the API docs
# (warnings as errors: broken intra-doc links, missing docs of the embedding API).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --check
cargo clippy --all-targets --features test-support -- -D warnings
RUSTDOCFLAGS="${RUSTDOCFLAGS:-} -D warnings" cargo doc --no-deps
