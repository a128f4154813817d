#!/usr/bin/env bash
# Installs the system packages ambit needs, when they are missing, for one of two jobs:
#   scripts/install-deps.sh render   rendering (scripts/render-default.sh): the Vulkan loader
#                                    and lavapipe, Mesa's CPU Vulkan driver
#   scripts/install-deps.sh test     the test suite (scripts/test.sh, the default): those plus
#                                    the Khronos validation layer (the tests require it),
#                                    chromium, in which the regress tests open the HTML report
#                                    of `ambit regress`, and fonts-dejavu-core, the font of the
#                                    `ambit study` chart and of the probe strips' labels
#   scripts/install-deps.sh fuzz     the fuzz targets (scripts/fuzz.sh): g++, with which
#                                    libfuzzer-sys builds libFuzzer
# Run as root to install; otherwise it only reports what is missing.
set -euo pipefail
job="${1:-test}"
case "$job" in
  render) packages=(libvulkan1 mesa-vulkan-drivers) ;;
  test) packages=(libvulkan1 mesa-vulkan-drivers vulkan-validationlayers chromium fonts-dejavu-core) ;;
  fuzz) packages=(g++) ;;
  *) echo "usage: scripts/install-deps.sh [render|test|fuzz] (got '$job')" >&2; exit 2 ;;
esac
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ]; then
    echo "installing: ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  else
    echo "missing packages: ${missing[*]} (run as root, or: sudo apt-get install ${missing[*]})" >&2
    exit 1
  fi
fi
if ! command -v cargo >/dev/null 2>&1; then
  echo "cargo not found: install a Rust toolchain (rustup, Rust >= 1.85)" >&2
  exit 1
fi
