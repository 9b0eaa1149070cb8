#!/usr/bin/env bash
# Runs every test: the C++ unit tests (doctest through ctest) and the Python suite
# (pytest). Sets up what is missing first (tools/setup.sh). Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
export PATH="$PWD/.venv/bin:$PATH"

# setup.sh built the C++ tests next to the Python module, in build/dev.
ctest --test-dir build/dev --no-tests=error --output-on-failure --timeout 300 2>&1 | tail -n 3

python -m pytest "$@"
