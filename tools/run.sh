#!/usr/bin/env bash
# The main job on the built-in default field: analyses it, plans a path with H-PSO (seed 1,
# the paper's budget) and writes the figures and summaries to out/ (or the folder given as
# the first argument): field.png, field_summary.json, plan.png, convergence.png,
# learning_curve.png and plan.json.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
out=${1:-out}
mkdir -p "$out"
.venv/bin/hpso field --out "$out/field.png" --json "$out/field_summary.json"
.venv/bin/hpso plan --method h-pso --seed 1 --json "$out/plan.json" --plot "$out/plan.png" \
  --convergence "$out/convergence.png" --curve "$out/learning_curve.png"
