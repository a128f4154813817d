#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ on the stable toolchain and runs them.
#
#   scripts/fuzz.sh [--smoke] [TARGET|all] [SECONDS]     default: all targets, 600 s each
#
# --smoke: the short run CI does (scripts/lint.sh: every target 6 s): an unoptimised
# instrumented build (dev profile, 5.6 CPU-min clean instead of ~16) into
# target/fuzz/smoke, run on a fresh corpus of the seeds only (the long-run corpora are not
# touched). It proves the targets build, start and survive their seeds plus a few thousand
# mutations; finding bugs is the long run's job.
#
# No nightly toolchain and no cargo-fuzz: the flags cargo-fuzz passes with `--sanitizer none`
# (SanitizerCoverage through LLVM, `--cfg fuzzing`, debug assertions, overflow checks) are
# stable rustc flags, and libfuzzer-sys builds libFuzzer itself with g++. They apply to the
# target's own units only (`--target HOST`), not to build scripts and proc macros.
#
# Corpora grow in target/fuzz/corpus/TARGET (seeded from the repository's samples and, where
# present, ../shared/data); crashes are written to fuzz/artifacts/TARGET/ and make the script
# exit 1. Each target's figures (runs, executions per second, corpus, crashes) go to
# target/fuzz/TARGET.stats (smoke-TARGET.stats) and are printed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
smoke=0
if [ "${1:-}" = "--smoke" ]; then smoke=1; shift; fi
which=${1:-all}
seconds=${2:-600}
all=(scene_toml suite_toml gltf environment)
if [ "$which" = all ]; then
  targets=("${all[@]}")
else
  case " ${all[*]} " in
    *" $which "*) targets=("$which") ;;
    *) echo "error: unknown fuzz target '$which' (one of: ${all[*]}, all)" >&2; exit 2 ;;
  esac
fi
case "$seconds" in
  ''|*[!0-9]*) echo "error: SECONDS must be a whole number, not '$seconds'" >&2; exit 2 ;;
esac

scripts/install-deps.sh fuzz
host=$(rustc -vV | sed -n 's/^host: //p')
out=$root/target/fuzz
profile=release
tag=
export CARGO_TARGET_DIR=$out/build
if [ "$smoke" = 1 ]; then
  profile=debug
  tag=smoke-
  export CARGO_TARGET_DIR=$out/smoke
fi
export RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing -Cdebug-assertions -Coverflow-checks"
echo "fuzz: building ${targets[*]} ($profile; first build ~4 (debug) or ~8 (release) min on 2 cores)" >&2
profile_flag=--release
[ "$smoke" = 1 ] && profile_flag=
cargo build $profile_flag --manifest-path fuzz/Cargo.toml --target "$host" \
  $(printf -- '--bin %s ' "${targets[@]}")

data=${AMBIT_TEST_DATA:-$root/../shared/data}
seed() { # target → folders of seed inputs
  case "$1" in
    scene_toml) echo "$root/samples/scenes" "$root/tests/regress/scenes" ;;
    suite_toml) echo "$root/tests/regress/suite.toml" "$root/tests/regress/scenes" ;;
    gltf) echo "$root/samples/scenes/assets" "$data/assimp-gltf2-tests" "$data/khronos-gltf-validator/test" ;;
    environment) echo "$root/samples/scenes/assets" ;;
  esac
}

crashed=0
for t in "${targets[@]}"; do
  corpus=$out/corpus/$t
  if [ "$smoke" = 1 ]; then
    corpus=$out/smoke-corpus/$t
    rm -rf "$corpus"
  fi
  artifacts=$root/fuzz/artifacts/$t
  mkdir -p "$corpus" "$artifacts"
  # Seeds: every file of the seed folders up to 64 KiB, named by its content's hash.
  for d in $(seed "$t"); do
    [ -e "$d" ] || continue
    find "$d" -type f -size -65k -print0 | while IFS= read -r -d '' f; do
      cp "$f" "$corpus/seed-$(sha1sum <"$f" | cut -c1-16)"
    done
  done
  log=$out/$tag$t.log
  echo "fuzz: $t for ${seconds} s (corpus $corpus: $(find "$corpus" -type f | wc -l) files)" >&2
  set +e
  "$CARGO_TARGET_DIR/$host/$profile/$t" "$corpus" \
    -max_total_time="$seconds" -print_final_stats=1 -rss_limit_mb=2048 -malloc_limit_mb=1024 \
    -timeout=10 -max_len=65536 -artifact_prefix="$artifacts/" -close_fd_mask=3 >"$log" 2>&1
  code=$?
  set -e
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  files=$(find "$corpus" -type f | wc -l)
  [ "$code" -ne 0 ] && crashed=1
  printf '%s: %s s, %s runs, %s exec/s, corpus %s files, exit %s\n' \
    "$t" "$seconds" "${runs:-?}" "${rate:-?}" "$files" "$code" | tee "$out/$tag$t.stats" >&2
  if [ "$code" -ne 0 ]; then
    grep -m3 -E "ERROR|panicked|SUMMARY|Test unit written" "$log" >&2 || true
  fi
done
exit $crashed
