#!/usr/bin/env bash
# Lint and type-check the Python layer: ruff (lint, format check) and mypy --strict.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
.venv/bin/python -m pip install -q ruff mypy 2> >(grep -v '^WARNING: Location' >&2)
.venv/bin/ruff check python tests tools
.venv/bin/ruff format --check python tests tools
.venv/bin/mypy
