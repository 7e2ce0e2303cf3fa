#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine (deploy/bootstrap.sh), builds cadre and runs every test tier
# under CTest. Usage: deploy/run-tests.sh [--sanitize|--sanitize-only] [-- extra ctest args]
#   --sanitize        also build build-asan with address,undefined sanitizers and run the unit tier there
#   --sanitize-only   only that sanitizer pass
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
sanitize=0
main=1
ctest_args=()
while (($#)); do
  case "$1" in
    --sanitize) sanitize=1 ;;
    --sanitize-only) sanitize=1; main=0 ;;
    --) shift; ctest_args=("$@"); break ;;
    -h|--help) sed -n 2,5p "$0"; exit 0 ;;
    *) echo "run-tests: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done

if ((main)); then
  CADRE_CMAKE_ARGS="-DCADRE_WERROR=ON ${CADRE_CMAKE_ARGS:-}" "$here/deploy/bootstrap.sh" "$here/build"
  ctest --test-dir "$here/build" --output-on-failure --timeout 600 -j "$(nproc)" "${ctest_args[@]}"
fi

if ((sanitize)); then
  CADRE_CMAKE_ARGS="-DCADRE_WERROR=ON -DCADRE_SANITIZER=address,undefined -DCADRE_BUILD_BENCHMARKS=OFF" \
    CADRE_BUILD_TARGET=cadre_unit_tests "$here/deploy/bootstrap.sh" "$here/build-asan"
  # The Raft simulations run 200 fault schedules in the main pass; 50 under the sanitizers
  # (5-10 times slower) keep the pass short and still run every kind of fault.
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 LSAN_OPTIONS="suppressions=$here/deploy/lsan.supp" \
    CADRE_SIM_SCHEDULES="${CADRE_SIM_SCHEDULES:-50}" \
    ctest --test-dir "$here/build-asan" --output-on-failure --timeout 900 -j "$(nproc)" -L unit
fi
