#!/usr/bin/env bash
# The C++ unit tests and the Python suite against an ASan + UBSan build of the core.
# Python itself is not instrumented, so libasan (and libstdc++, which it must precede)
# are preloaded and leak detection is off. pybullet (the sim extra) runs under the preloaded
# sanitizer too, so the walking, vision and navigation tests are part of the run.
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
# -O1 -g1 and a unity build (batches of 6 sources) compile in 173 s instead of the 402 s of
# RelWithDebInfo's -O2 -g (2 cores, BENCHMARKS.md), for 10-30 % slower tests; the dev build
# compiles every source on its own, so a missing include still shows there.
"$venv/bin/python" -m pip install -q --no-build-isolation -Cbuild-dir=build/asan-py \
  -Ccmake.define.HPSO_SANITIZE=ON -Ccmake.define.HPSO_BUILD_PYTHON=ON \
  -Ccmake.define.HPSO_BUILD_TESTS=ON -Ccmake.build-type=RelWithDebInfo \
  "-Ccmake.define.CMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
  -Ccmake.define.CMAKE_UNITY_BUILD=ON -Ccmake.define.CMAKE_UNITY_BUILD_BATCH_SIZE=6 \
  ".[test,plot,sim]" 2> >(grep -v '^WARNING: Location' >&2)

ASAN_OPTIONS=detect_leaks=0 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build/asan-py --no-tests=error --output-on-failure --timeout 600 2>&1 | tail -n 3

libasan=$(g++ -print-file-name=libasan.so)
libstdcxx=$(g++ -print-file-name=libstdc++.so)
# Run from tests/ so that the installed (sanitized) package is imported, not the sources.
(cd tests && LD_PRELOAD="$libasan $libstdcxx" ASAN_OPTIONS=detect_leaks=0 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  "../$venv/bin/python" -m pytest -c ../pyproject.toml --rootdir=.. -q -m "not slow" -p no:cacheprovider .)
