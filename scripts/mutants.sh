#!/usr/bin/env bash
# Mutation testing of the numerical core and the renderer's logic with cargo-mutants (not part
# of CI: each mutant is a rebuild). Runs each module with the test binaries that exercise it,
# then prints caught / missed / unviable / timeout per module.
#
#   scripts/mutants.sh [--shard K/N]
#                      [--module lighting|reference|compare|scene|render|frame|stats|regress]... [--iterate]
#                      [--in-place] [--tests ARGS] [--timeout SECS] [--re REGEX]...
#
# --shard K/N   test the K-th of N round-robin slices of each module's mutants (deterministic:
#               cargo-mutants numbers mutants in source order); default: all of them.
# --module M    only these modules (repeatable); default: all eight.
# --iterate     re-test only what a previous run in mutants.out/ did not catch.
# --in-place    mutate and build this tree itself (no scratch copy; use on a throw-away copy).
# --tests ARGS  cargo test target arguments to use instead of each module's own list
#               (e.g. "--lib --test cpu" to measure the suite without a binary).
# --timeout S   seconds one mutant's tests may run before it counts as a timeout (default 300).
# --re REGEX    only the mutants whose names match (repeatable; re-test survivors by exact name).
# Every mutant runs the test binaries that exercise its module (tests/cpu, tests/gpu, tests/cli
# hold one kind of test each; the slow files, tests/gpu/environment_scale.rs and
# tests/cli/study.rs, ~30 s each, share their binaries with the rest, so one pass runs all).
# Results: mutants.out/<module>/mutants.out/{outcomes.json,missed.txt,caught.txt,...}, the
# second pass in mutants.out/<module>-slow/.
# Mutants found equivalent are to be excluded in .cargo/mutants.toml (exclude_re), each with a one-line reason.
set -euo pipefail
cd "$(dirname "$0")/.."

shard=""
where=(--copy-target=true)
tests_override=""
timeout=300
modules=()
extra=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        --shard) shard="$2"; shift 2 ;;
        --module) modules+=("$2"); shift 2 ;;
        --iterate) extra+=(--iterate); shift ;;
        --tests) tests_override="$2"; shift 2 ;;
        --in-place) where=(--in-place); shift ;;
        --timeout) timeout="$2"; shift 2 ;;
        --re) extra+=(--re "$2"); shift 2 ;;
        -h|--help) sed -n '2,24p' "$0"; exit 0 ;;
        *) echo "mutants.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    esac
done
[[ ${#modules[@]} -eq 0 ]] && modules=(lighting reference compare scene render frame stats regress)
if [[ -n "$shard" && ! "$shard" =~ ^[0-9]+/[1-9][0-9]*$ ]]; then
    echo "mutants.sh: --shard wants K/N with 0 <= K < N, got '$shard'" >&2
    exit 2
fi


# The files of each module, and the test binaries that exercise them (the rest of the suite
# is GPU- or CLI-heavy and adds build and run time without testing these files more).
files_of() {
    case "$1" in
        lighting) echo "engine/lighting/**" ;;
        reference) echo "engine/reference/**" ;;
        compare) echo "engine/compare.rs" ;;
        scene) echo "engine/scene/**" ;;
        render) echo "engine/render/**" ;;
        frame) echo "engine/frame.rs" ;;
        stats) echo "engine/stats.rs" ;;
        regress) echo "engine/regress/**" ;;
        *) echo "mutants.sh: unknown module '$1' (lighting, reference, compare, scene, render," \
                "frame, stats, regress)" >&2
           exit 2 ;;
    esac
}
tests_of() {
    if [[ -n "$tests_override" ]]; then echo "$tests_override"; return; fi
    # --lib: the modules' own unit tests are the closest checks (without it, cargo-mutants
    # measured 5 of 19 lighting mutants missed that unit tests catch).
    case "$1" in
        lighting) echo "--lib --test cpu --test gpu --test cli" ;;
        reference) echo "--lib --test cpu --test gpu" ;;
        compare) echo "--lib --test cpu --test gpu" ;;
        scene) echo "--lib --test cpu --test cli" ;;
        # The renderer: its unit tests (the feature analysis, layouts), the layout mirrors in
        # tests/cpu and every frame test in tests/gpu (tests/cli renders through them too, at
        # twice the run time, without reaching code the GPU tests do not).
        render) echo "--lib --test cpu --test gpu" ;;
        # Frames are written and read back by the command line (PNG, EXR, goldens).
        frame) echo "--lib --test cpu --test cli" ;;
        # Percentiles and intervals: unit tests, and the bench commands' reports.
        stats) echo "--lib --test cli" ;;
        # The regression runner: unit tests, tests/cpu's properties, `ambit regress` in tests/cli.
        regress) echo "--lib --test cpu --test cli" ;;
    esac
}

# Unknown modules are refused before anything is installed or built.
for m in "${modules[@]}"; do
    files_of "$m" >/dev/null
done

if ! cargo mutants --version >/dev/null 2>&1; then
    echo "installing cargo-mutants (cargo install --locked cargo-mutants)" >&2
    cargo install --locked cargo-mutants
fi

# Test binaries run only on what the first pass misses: none since the slow files share the
# binaries above (kept for a future slow binary of its own).
slow_tests_of() {
    :
}

# One cargo-mutants pass over module $1 into output $2 with tests $3 and timeout $4.
run_pass() {
    local m="$1" out="$2" tests="$3" secs="$4"; shift 4
    local args=(--file "$(files_of "$m")" "${where[@]}" --baseline=skip --timeout "$secs"
                --build-timeout 1800 --output "$out" "$@")
    for t in $tests; do args+=(--cargo-arg="$t"); done
    # Every listed binary runs even after one fails (the log says which tests caught what);
    # no debug info for this crate: the rebuild per mutant is the cost.
    args+=(--cargo-arg=--no-fail-fast --cargo-arg=--config=profile.dev.package.ambit.debug=0)
    # The integration binaries require the test hooks (Cargo.toml, `test-support`): without
    # the feature cargo refuses to build them and every mutant would count as unviable.
    args+=(--features test-support)
    mkdir -p "$out"
    nice -n 19 cargo mutants "${args[@]}" || true
}

export AMBIT_VALIDATION=require
for m in "${modules[@]}"; do
    files_of "$m" >/dev/null
    sharding=()
    [[ -n "$shard" ]] && sharding=(--shard "$shard" --sharding round-robin)
    echo "== $m: $(files_of "$m"), tests: $(tests_of "$m")" >&2
    run_pass "$m" "mutants.out/$m" "$(tests_of "$m")" "$timeout" "${sharding[@]}" "${extra[@]}"
    slow=$(slow_tests_of "$m")
    missed="mutants.out/$m/mutants.out/missed.txt"
    rm -rf "mutants.out/$m-slow"
    if [[ -n "$slow" && -s "$missed" ]]; then
        # One exact-name pattern per missed mutant (regex-escaped).
        mapfile -t res < <(python3 -c 'import re,sys
for l in open(sys.argv[1]):
    l = l.rstrip("\n")
    if l: print("--re=^" + re.escape(l) + "$")' "$missed")
        echo "== $m: $(wc -l < "$missed") missed, re-tested with $slow as well" >&2
        # The slow binaries run ~60 s more on 2 cores.
        run_pass "$m" "mutants.out/$m-slow" "$(tests_of "$m") $slow" "$((timeout + 120))" "${res[@]}"
    fi
done

python3 - "${modules[@]}" <<'EOF'
import json, os, sys
print(f"{'module':10} {'mutants':>7} {'caught':>6} {'missed':>6} {'unviable':>8} {'timeout':>7} {'caught/viable':>13}")
def outcomes(path):
    """Mutant name -> summary of one pass's outcomes.json ({} when the pass did not run)."""
    if not os.path.exists(path):
        return {}
    return {o["scenario"]["Mutant"]["name"]: o["summary"]
            for o in json.load(open(path))["outcomes"] if o.get("scenario") != "Baseline"}

for m in sys.argv[1:]:
    path = os.path.join("mutants.out", m, "mutants.out", "outcomes.json")
    if not os.path.exists(path):
        print(f"{m:10} (no outcomes: {path})")
        continue
    result = outcomes(path)
    # The slow pass re-tested what the fast one missed: its verdict replaces the first.
    slow = outcomes(os.path.join("mutants.out", m + "-slow", "mutants.out", "outcomes.json"))
    result.update(slow)
    counts = {"CaughtMutant": 0, "MissedMutant": 0, "Unviable": 0, "Timeout": 0}
    for s in result.values():
        counts[s] = counts.get(s, 0) + 1
    c, mi, u, t = (counts[k] for k in ("CaughtMutant", "MissedMutant", "Unviable", "Timeout"))
    viable = c + mi + t
    frac = f"{100.0 * c / viable:.1f} %" if viable else "-"
    print(f"{m:10} {c + mi + u + t:7} {c:6} {mi:6} {u:8} {t:7} {frac:>13}")
    for name, s in sorted(result.items()):
        if s in ("MissedMutant", "Timeout"):
            print(f"    {'missed' if s == 'MissedMutant' else 'timeout'}: {name}")
EOF
