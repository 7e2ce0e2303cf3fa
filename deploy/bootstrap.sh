#!/usr/bin/env bash
# Installs every Debian 12 package cadre needs to build and test, then configures and builds.
# Idempotent: safe to run again. Usage: deploy/bootstrap.sh [--no-build] [BUILD_DIR]
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir="$here/build"
do_build=1
for arg in "$@"; do
  case "$arg" in
    --no-build) do_build=0 ;;
    -h|--help) sed -n 2,3p "$0"; exit 0 ;;
    *) build_dir=$arg ;;
  esac
done

packages=(
  build-essential cmake ninja-build pkg-config git
  clang-14 libclang-rt-14-dev clang-format clang-tidy
  libgtest-dev libgmock-dev libbenchmark-dev
  libyaml-cpp-dev libcli11-dev libfmt-dev libspdlog-dev nlohmann-json3-dev
  liblemon-dev libglpk-dev libeigen3-dev python3-scipy
  libsqlite3-dev libsystemd-dev libraft-dev
  cyclonedds-dev cyclonedds-tools libcycloneddsidl0
  libopencv-dev libreadline-dev libncurses-dev
  iproute2 tmux procps
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  echo "bootstrap: installing ${#missing[@]} packages: ${missing[*]}"
  "${sudo_cmd[@]}" apt-get update
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
else
  echo "bootstrap: all ${#packages[@]} packages already installed"
fi

if ((do_build)); then
  cmake -S "$here" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo ${CADRE_CMAKE_ARGS:-}
  # CADRE_BUILD_TARGET: build only that target (e.g. cadre_unit_tests for the sanitizer pass).
  cmake --build "$build_dir" --parallel "$(nproc)" ${CADRE_BUILD_TARGET:+--target "$CADRE_BUILD_TARGET"}
fi
