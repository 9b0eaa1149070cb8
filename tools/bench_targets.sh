#!/bin/bash
# The issue 16 speed targets in one run: the potential field on six maps (with the exact sum
# and the reference in the same process), the paper's H-PSO and the headline planner on the
# default field (alternating with a baseline binary when one is given), and one plan from a
# fresh bitmap through Python.
#   bash tools/bench_targets.sh OUT_DIR [BASELINE_HPSO_BENCH]
# Writes OUT_DIR/field.jsonl, plan_paper.jsonl, plan_headline.jsonl, one_shot.txt, log.txt.
set -u
out=${1:?usage: bash tools/bench_targets.sh OUT_DIR [BASELINE_HPSO_BENCH]}
baseline=${2:-}
cd "$(dirname "$0")/.."
mkdir -p "$out"
bench=build/dev/hpso_bench
log() { echo "$(date -u +%H:%M:%S) load $(cut -d' ' -f1-3 /proc/loadavg) $*" | tee -a "$out/log.txt"; }
log "start $(git rev-parse --short HEAD)"
for map in "--field default --repeats 51 --reference-repeats 5" \
    "--map noise --size 512x512 --repeats 9 --reference-repeats 1" \
    "--map rooms --size 512x512 --repeats 9 --reference-repeats 1" \
    "--map rooms --room 10 --size 512x512 --repeats 9 --reference-repeats 1" \
    "--map walls --size 2000x2000 --repeats 7 --reference-repeats 1" \
    "--map specks --size 1000x1000 --obstacles 40000 --repeats 7 --reference-repeats 1"; do
    log "field $map"
    # shellcheck disable=SC2086
    $bench field $map --json >>"$out/field.jsonl"
done
binaries=($bench)
[ -n "$baseline" ] && binaries=("$baseline" $bench)
for round in 1 2 3; do
    for binary in "${binaries[@]}"; do
        log "round $round: paper H-PSO, $binary"
        "$binary" plan --field default --runs 200 --json |
            sed "s|^{|{\"binary\": \"$binary\", |" >>"$out/plan_paper.jsonl"
        log "round $round: headline, $binary"
        "$binary" plan --field default --runs 200 --refine --corridor 6 --spread 5 --stall 5 --json |
            sed "s|^{|{\"binary\": \"$binary\", |" >>"$out/plan_headline.jsonl"
    done
done
log "one shot"
.venv/bin/python -m pytest tests/benchmarks/test_bench_plan.py -k "one_shot or planning_context" \
    --benchmark-enable --benchmark-columns=median,iqr,min,rounds -q -p no:randomly \
    >"$out/one_shot.txt" 2>&1
log done
