#!/bin/sh
# Interleaved A/B whole-process timings of two ambit binaries on the real-size files that
# `AMBIT_BENCH_KEEP=DIR scripts/bench-real-size.sh` leaves in DIR (sky4096.hdr, scene.toml):
# every `ambient fit` model, `render` and `render --reference`, ROUNDS rounds (default 3),
# A then B each time; prints the median wall time of each and the ratio B/A.
# Usage: scripts/ab-real-size.sh A_BIN B_BIN DIR [ROUNDS]
set -e
a=$(realpath "$1"); b=$(realpath "$2"); dir=$3; rounds=${4:-3}
cd "$dir"
out=$(mktemp -d)
run() { # label binary args...
    label=$1; bin=$2; shift 2
    s=$(date +%s.%N); "$bin" "$@" > /dev/null 2>&1; e=$(date +%s.%N)
    echo "$e - $s" | bc >> "$out/$label"
}
i=0
while [ $i -lt "$rounds" ]; do
    for m in constant hemispheric sh4 sh9 six_direction cubemap; do
        for side in a b; do
            eval bin=\$$side
            run "$side.fit_$m" "$bin" ambient fit --env sky4096.hdr --model $m
        done
    done
    for side in a b; do
        eval bin=\$$side
        run "$side.render" "$bin" render scene.toml --out "$out/$side.png" --exr "$out/$side.exr"
        run "$side.render_reference" "$bin" render scene.toml --reference --out "$out/$side-ref.png" --exr "$out/$side-ref.exr"
    done
    i=$((i + 1))
done
median() { sort -n "$1" | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR+1)/2] : (v[NR/2] + v[NR/2+1]) / 2}'; }
printf "%-22s %8s %8s %8s\n" command "A (s)" "B (s)" "B/A"
for m in fit_constant fit_hemispheric fit_sh4 fit_sh9 fit_six_direction fit_cubemap render render_reference; do
    ma=$(median "$out/a.$m"); mb=$(median "$out/b.$m")
    printf "%-22s %8.2f %8.2f %8.2f\n" "$m" "$ma" "$mb" "$(echo "$mb / $ma" | bc -l)"
done
rm -rf "$out"
