#!/usr/bin/env bash
# The main job on the built-in default field: analyses it and writes the figures and a
# summary to out/ (or the folder given as the first argument).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
out=${1:-out}
mkdir -p "$out"
.venv/bin/hpso field --out "$out/field.png" --json "$out/field_summary.json"
