#!/usr/bin/env bash
# Runs the whole test suite with the Vulkan validation layer required.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
export AMBIT_VALIDATION=require
cargo test --all-targets "$@"
