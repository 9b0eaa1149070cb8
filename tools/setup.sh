#!/usr/bin/env bash
# Brings this checkout to a working state on Debian 12 (as root, or with sudo): Debian
# packages, a virtual environment in .venv, and an editable build of hpso_cpp with its test
# dependencies. Each step is skipped when already done, so a second run takes seconds.
#
# Environment: PYTHON (interpreter for the venv, default python3), HPSO_EXTRAS (pip extras,
# default "plot,test,sim,peers": pybullet for the walking validation, ompl for the peer planners).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

debian_packages=(g++ libeigen3-dev libopencv-core-dev libopencv-imgproc-dev doctest-dev nlohmann-json3-dev
  libpng-dev)
python=${PYTHON:-python3}
extras=${HPSO_EXTRAS:-plot,test,sim,peers}

log() { printf '[setup] %s\n' "$*" >&2; }

# 1. Debian packages (only those missing).
missing=()
if ! command -v "$python" >/dev/null 2>&1; then
  missing+=(python3 python3-venv python3-dev)
elif ! "$python" -c 'import venv, ensurepip' >/dev/null 2>&1; then
  missing+=(python3-venv python3-dev)
fi
for pkg in "${debian_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if ((${#missing[@]})); then
  log "installing Debian packages: ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# 2. The virtual environment with the build tools (pybind11 from PyPI, not Debian's).
if [ ! -x .venv/bin/python ]; then
  log "creating .venv"
  "$python" -m venv .venv
fi
venv_python="$root/.venv/bin/python"
# pip install, without the warnings some hosts' pip configuration prints for absent mirrors.
pip_quiet() { "$venv_python" -m pip install "$@" 2> >(grep -v '^WARNING: Location' >&2); }

# 3. The package, rebuilt when a C++/CMake input changed, a Python file was added or
# removed (the editable install maps files by name), or the extras changed. Its CMake build
# in build/dev also builds the C++ tests and hpso_bench, warnings as errors (tools/test.sh
# runs them from there), so the core is compiled once.
stamp=.venv/.hpso-build-stamp
defines=(-Ccmake.define.HPSO_BUILD_PYTHON=ON -Ccmake.define.HPSO_BUILD_TESTS=ON
  -Ccmake.define.HPSO_WERROR=ON)
signature="$extras ${defines[*]} $(find python -name '*.py' -o -name '*.json' -o -name '*.pyi' | sort | md5sum)"
stale=$(find CMakeLists.txt pyproject.toml cpp tests/cpp -newer "$stamp" -type f 2>/dev/null | head -1 || true)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$signature" ] || [ -n "$stale" ]; then
  log "installing build tools and hpso_cpp[$extras] (editable)"
  pip_quiet -q --upgrade pip
  pip_quiet -q "scikit-build-core>=0.10" "pybind11>=2.12" cmake ninja
  pip_quiet -q --no-build-isolation -Cbuild-dir=build/dev "${defines[@]}" -e ".[$extras]"
  echo "$signature" > "$stamp"
fi
