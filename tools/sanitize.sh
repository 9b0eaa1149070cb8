#!/usr/bin/env bash
# The C++ unit tests and the Python suite against an ASan + UBSan build of the core.
# Python itself is not instrumented, so libasan (and libstdc++, which it must precede)
# are preloaded and leak detection is off.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
export PATH="$PWD/.venv/bin:$PATH"

# A second environment holding a sanitized, non-editable build of the package. The same
# CMake build (build/asan-py) also builds the C++ tests, so the core is compiled once.
venv=build/asan-venv
[ -x "$venv/bin/python" ] || python -m venv "$venv"
"$venv/bin/python" -m pip install -q "scikit-build-core>=0.10" "pybind11>=2.12" cmake ninja \
  2> >(grep -v '^WARNING: Location' >&2)
"$venv/bin/python" -m pip install -q --no-build-isolation -Cbuild-dir=build/asan-py \
  -Ccmake.define.HPSO_SANITIZE=ON -Ccmake.define.HPSO_BUILD_PYTHON=ON \
  -Ccmake.define.HPSO_BUILD_TESTS=ON \
  -Ccmake.build-type=RelWithDebInfo ".[test,plot]" 2> >(grep -v '^WARNING: Location' >&2)

ASAN_OPTIONS=detect_leaks=0 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build/asan-py --no-tests=error --output-on-failure --timeout 600 2>&1 | tail -n 3

libasan=$(g++ -print-file-name=libasan.so)
libstdcxx=$(g++ -print-file-name=libstdc++.so)
# Run from tests/ so that the installed (sanitized) package is imported, not the sources.
(cd tests && LD_PRELOAD="$libasan $libstdcxx" ASAN_OPTIONS=detect_leaks=0 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  "../$venv/bin/python" -m pytest -c ../pyproject.toml --rootdir=.. -q -m "not slow" -p no:cacheprovider .)
