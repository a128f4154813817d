#!/usr/bin/env bash
# Mutation testing of the numerical core with cargo-mutants (not part of CI: each mutant is a
# rebuild). Runs each module with the test binaries that exercise it, then prints caught /
# missed / unviable / timeout per module.
#
#   scripts/mutants.sh [--shard K/N] [--module lighting|reference|compare|scene]... [--iterate]
#
# --shard K/N   test the K-th of N round-robin slices of each module's mutants (deterministic:
#               cargo-mutants numbers mutants in source order); default: all of them.
# --module M    only these modules (repeatable); default: all four.
# --iterate     re-test only what a previous run in mutants.out/ did not catch.
# --in-place    mutate and build this tree itself (no scratch copy; use on a throw-away copy).
# --tests ARGS  cargo test target arguments to use instead of each module's own list
#               (e.g. "--test lighting_closed_form" to measure the suite without a file).
# Results: mutants.out/<module>/mutants.out/{outcomes.json,missed.txt,caught.txt,...}.
# Mutants found equivalent are to be excluded in .cargo/mutants.toml (exclude_re), each with a one-line reason.
set -euo pipefail
cd "$(dirname "$0")/.."

shard=""
where=(--copy-target=true)
tests_override=""
modules=()
extra=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        --shard) shard="$2"; shift 2 ;;
        --module) modules+=("$2"); shift 2 ;;
        --iterate) extra+=(--iterate); shift ;;
        --tests) tests_override="$2"; shift 2 ;;
        --in-place) where=(--in-place); shift ;;
        -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
        *) echo "mutants.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    esac
done
[[ ${#modules[@]} -eq 0 ]] && modules=(lighting reference compare scene)
if [[ -n "$shard" && ! "$shard" =~ ^[0-9]+/[1-9][0-9]*$ ]]; then
    echo "mutants.sh: --shard wants K/N with 0 <= K < N, got '$shard'" >&2
    exit 2
fi

if ! cargo mutants --version >/dev/null 2>&1; then
    echo "installing cargo-mutants (cargo install --locked cargo-mutants)" >&2
    cargo install --locked cargo-mutants
fi

# The files of each module, and the test binaries that exercise them (the rest of the suite
# is GPU- or CLI-heavy and adds build and run time without testing these files more).
files_of() {
    case "$1" in
        lighting) echo "engine/lighting/**" ;;
        reference) echo "engine/reference/**" ;;
        compare) echo "engine/compare.rs" ;;
        scene) echo "engine/scene/**" ;;
        *) echo "mutants.sh: unknown module '$1' (lighting, reference, compare, scene)" >&2
           exit 2 ;;
    esac
}
tests_of() {
    if [[ -n "$tests_override" ]]; then echo "$tests_override"; return; fi
    # --lib: the modules' own unit tests are the closest checks (without it, cargo-mutants
    # measured 5 of 19 lighting mutants missed that unit tests catch).
    case "$1" in
        lighting) echo "--lib --test lighting_closed_form --test lighting_external --test independent_checks --test ambient_gpu --test cli_ambient --test stress --test bad_input --test properties --test environment_scale --test study" ;;
        reference) echo "--lib --test reference_closed_form --test gpu_vs_reference --test stress" ;;
        compare) echo "--lib --test compare_metrics --test gpu_vs_reference" ;;
        scene) echo "--lib --test scene_file --test gltf_import --test gltf_accessors --test bad_input --test properties --test cli_errors" ;;
    esac
}

export AMBIT_VALIDATION=require
for m in "${modules[@]}"; do
    files=$(files_of "$m")
    args=(--file "$files" "${where[@]}" --baseline=skip --timeout 300
          --build-timeout 1800 --output "mutants.out/$m" "${extra[@]}")
    [[ -n "$shard" ]] && args+=(--shard "$shard" --sharding round-robin)
    mkdir -p "mutants.out/$m"
    echo "== $m: $files, tests: $(tests_of "$m")" >&2
    for t in $(tests_of "$m"); do args+=(--cargo-arg="$t"); done
    # Every listed binary runs even after one fails (the log says which tests caught what);
    # no debug info for this crate: the rebuild per mutant is the cost.
    args+=(--cargo-arg=--no-fail-fast --cargo-arg=--config=profile.dev.package.ambit.debug=0)
    nice -n 19 cargo mutants "${args[@]}" || true
done

python3 - "${modules[@]}" <<'EOF'
import json, os, sys
print(f"{'module':10} {'mutants':>7} {'caught':>6} {'missed':>6} {'unviable':>8} {'timeout':>7} {'caught/viable':>13}")
for m in sys.argv[1:]:
    path = os.path.join("mutants.out", m, "mutants.out", "outcomes.json")
    if not os.path.exists(path):
        print(f"{m:10} (no outcomes: {path})")
        continue
    counts = {"CaughtMutant": 0, "MissedMutant": 0, "Unviable": 0, "Timeout": 0}
    for o in json.load(open(path))["outcomes"]:
        if o.get("scenario") == "Baseline":
            continue
        s = o.get("summary")
        counts[s] = counts.get(s, 0) + 1
    c, mi, u, t = (counts[k] for k in ("CaughtMutant", "MissedMutant", "Unviable", "Timeout"))
    viable = c + mi + t
    frac = f"{100.0 * c / viable:.1f} %" if viable else "-"
    print(f"{m:10} {c + mi + u + t:7} {c:6} {mi:6} {u:8} {t:7} {frac:>13}")
    missed = os.path.join("mutants.out", m, "mutants.out", "missed.txt")
    if os.path.exists(missed):
        for line in open(missed):
            print(f"    missed: {line.rstrip()}")
EOF
