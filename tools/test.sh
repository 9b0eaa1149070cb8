#!/usr/bin/env bash
# Runs every test: the C++ unit tests (doctest through ctest) and the Python suite
# (pytest). Sets up what is missing first (tools/setup.sh). Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
export PATH="$PWD/.venv/bin:$PATH"

cmake -S . -B build/cpp-tests -G Ninja -DHPSO_BUILD_TESTS=ON -DHPSO_BUILD_PYTHON=OFF \
  -DHPSO_WERROR=ON >/dev/null
cmake --build build/cpp-tests
ctest --test-dir build/cpp-tests --output-on-failure --timeout 300 2>&1 | tail -n 3

python -m pytest "$@"
