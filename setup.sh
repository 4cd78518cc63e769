#!/usr/bin/env bash
# One set-up step for a Debian 12 machine: installs the Debian packages mergemu needs that are
# missing, then configures and builds (Release) into ./build.
#   MERGEMU_BUILD_DIR   build directory (default: build)
#   MERGEMU_CMAKE_ARGS  extra arguments for cmake's configure step
#   --fuzz (or MERGEMU_FUZZ=1)  also installs clang and its libFuzzer runtime, for
#                       tests/fuzz/run.sh (which builds the fuzz targets into build-fuzz)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

fuzz=${MERGEMU_FUZZ:-0}
for arg in "$@"; do
  case "$arg" in
    --fuzz) fuzz=1 ;;
    *) echo "setup: unknown argument $arg (known: --fuzz)" >&2; exit 2 ;;
  esac
done

packages=(
  cmake g++ make pkg-config
  libeigen3-dev libboost-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  sumo sumo-tools
  gnuplot-nox
  clang-tidy-14
  # sumo-gui comes with Debian's sumo package; xvfb runs it headless in the --gui test.
  xvfb xauth
)
if [ "$fuzz" = 1 ]; then
  packages+=(clang-14 libclang-rt-14-dev)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  as_root=()
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "setup: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
    as_root=(sudo)
  fi
  "${as_root[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

build_dir=${MERGEMU_BUILD_DIR:-build}
# The function-size lint (clang-tidy-14, installed above) is a ctest test of the build
# (lint.function_size); MERGEMU_CMAKE_ARGS=-DMERGEMU_LINT_FUNCTION_SIZE=OFF leaves it out.
# shellcheck disable=SC2086  # MERGEMU_CMAKE_ARGS is a list of arguments.
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DMERGEMU_LINT_FUNCTION_SIZE=ON \
  ${MERGEMU_CMAKE_ARGS:-}
cmake --build "$build_dir" -j "$(nproc)"
echo "setup: built $build_dir/mergemu"
