#!/usr/bin/env bash
# The main job on the built-in default field: analyses it, plans a path with H-PSO (seed 1,
# the paper's budget), walks that path in 20 seeded trials with the kinematic PyBullet
# humanoid, and writes the figures and summaries to out/ (or the folder given as the first
# argument): field.png, field_summary.json, plan.png, convergence.png, learning_curve.png,
# plan.json, validate.json, walk/overhead.png, walk/oblique.png, walk/head.png and walk.gif.
# Then it plans once more with our fastest planner (not in the paper: the corridor search and
# the refinement stage, no swarm) for plan_corridor.json and plan_corridor.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
out=${1:-out}
mkdir -p "$out"
.venv/bin/hpso field --out "$out/field.png" --json "$out/field_summary.json"
.venv/bin/hpso plan --method h-pso --seed 1 --json "$out/plan.json" --plot "$out/plan.png" \
  --convergence "$out/convergence.png" --curve "$out/learning_curve.png"
.venv/bin/hpso validate --method h-pso --seed 1 --trials 20 --no-progress \
  --json "$out/validate.json" --frames "$out/walk" --gif "$out/walk.gif"
.venv/bin/hpso plan --corridor --refine --iterations 0 --particles 1 --restarts 0 --seed 1 \
  --json "$out/plan_corridor.json" --plot "$out/plan_corridor.png"
