#!/usr/bin/env bash
# The scale curve of docs/performance.md ("Scale"), as one re-runnable command.
#
# For each N: a synthetic grid (`freqstudy generate grid --buses N --seed SEED`), whose study
# trips the largest unit but the slack at 1 s and runs 20 s at 10 ms (2 000 steps); the whole
# `freqstudy run` process on one thread (RAYON_NUM_THREADS=1), best of RUNS. Prints the
# table (the DAE's unknowns from `freqstudy emit dae`, the time per simulated second, per
# step and per step and unknown) and the exponent b of the least-squares fit t = a·N^b over
# every N, and between each N and the next.
#
# Usage: tools/scale.sh [N...]              (default: 10 100 1000 10000)
# Environment: RUNS (default 3), SEED (1), FREQSTUDY (target/release/freqstudy, built if
# absent), GB (a path to ANDES's GBnetwork.m: adds the 2 224-bus GB network, imported with
# classical machines by `freqstudy import matpower --frequency 50`, its first generator
# tripped at 1 s, 20 s at 10 ms), KEEP (a directory to keep the generated files in).
set -euo pipefail

cd "$(dirname "$0")/.."
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(10 100 1000 10000)
runs=${RUNS:-3}
seed=${SEED:-1}
bin=${FREQSTUDY:-target/release/freqstudy}
if [ ! -x "$bin" ]; then
    cargo build --release --quiet
fi
work=${KEEP:-$(mktemp -d)}
mkdir -p "$work"
[ -n "${KEEP:-}" ] || trap 'rm -rf "$work"' EXIT

now() { date +%s.%N; }

# Best wall time (s) of `runs` runs of the study in $1.
best_run() {
    local best="" t0 t1 t
    for _ in $(seq "$runs"); do
        t0=$(now)
        RAYON_NUM_THREADS=1 "$bin" run "$1" -o "$work/out" > /dev/null
        t1=$(now)
        t=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.4f", b - a }')
        if [ -z "$best" ] || awk -v t="$t" -v b="$best" 'BEGIN { exit !(t < b) }'; then best=$t; fi
    done
    echo "$best"
}

# The DAE's unknowns of the study in $1.
unknowns() {
    "$bin" emit dae "$1" | sed -n 3p | awk '{ print $1 }'
}

rows=()
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(nproc) cores; $("$bin" --version)"
echo "runs: best of $runs, one thread; seed $seed; 20 s simulated at 10 ms (2 000 steps)"
echo
printf '%-16s %8s %7s %9s %10s %12s %12s %14s\n' case buses units unknowns "run s" "s per sim s" "ms per step" "µs/step/unk."
for n in "${sizes[@]}"; do
    f="$work/grid_$n.study"
    "$bin" generate grid --buses "$n" --seed "$seed" -o "$f" > /dev/null
    units=$(grep -c '^generator ' "$f")
    unk=$(unknowns "$f")
    t=$(best_run "$f")
    rows+=("$n $t")
    awk -v n="$n" -v u="$units" -v k="$unk" -v t="$t" 'BEGIN {
        printf "%-16s %8d %7d %9d %10.3f %12.4f %12.3f %14.3f\n", "grid_" n, n, u, k, t, t / 20, t / 2000 * 1e3, t / 2000 / k * 1e6 }'
done
if [ -n "${GB:-}" ]; then
    "$bin" import matpower --frequency 50 "$GB" -o "$work/gb.study" > /dev/null 2>&1
    first=$(grep -m1 -o '^generator [A-Za-z0-9_]*' "$work/gb.study" | cut -d' ' -f2)
    cat > "$work/gb_trip.study" <<EOF
use "gb.study"
study gen_trip {
    loads constant impedance
    simulate 20 s step 10 ms
    at 1 s trip generator $first
    record frequency(coi)
}
EOF
    units=$(grep -c '^generator ' "$work/gb.study")
    unk=$(unknowns "$work/gb_trip.study")
    t=$(best_run "$work/gb_trip.study")
    awk -v u="$units" -v k="$unk" -v t="$t" 'BEGIN {
        printf "%-16s %8d %7d %9d %10.3f %12.4f %12.3f %14.3f\n", "GB (GENCLS)", 2224, u, k, t, t / 20, t / 2000 * 1e3, t / 2000 / k * 1e6 }'
fi
echo
printf '%s\n' "${rows[@]}" | awk '
    { x[NR] = log($1); y[NR] = log($2); n[NR] = $1; t[NR] = $2 }
    END {
        if (NR < 2) exit
        for (i = 1; i <= NR; i++) { sx += x[i]; sy += y[i]; sxx += x[i] * x[i]; sxy += x[i] * y[i] }
        b = (NR * sxy - sx * sy) / (NR * sxx - sx * sx)
        printf "fitted exponent (t = a·N^b, least squares over every N): b = %.2f\n", b
        for (i = 2; i <= NR; i++)
            printf "  between N = %d and %d: b = %.2f\n", n[i-1], n[i], log(t[i] / t[i-1]) / log(n[i] / n[i-1])
    }'
