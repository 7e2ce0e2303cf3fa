#!/usr/bin/env bash
# cyclone_whc_fix.sh SRC_DIR [BUILD_DIR]: shows where the leader's RSS growth comes from. Builds
# libddsc twice from a Cyclone DDS 0.10.2 source tree SRC_DIR (as the Debian package is built,
# without the tools), once as it is and once with deploy/patches/cyclonedds-0.10.2-whc-tkmap-unref.patch
# (upstream's fix, in 11.0.0 and no 0.10.x), then runs dds_unregister_memory against Debian's
# library and each build (LD_LIBRARY_PATH; the ABI is the same). About 4 minutes on 2 cores.
# Needs: cmake, ninja, gcc, patch; BUILD_DIR (default ../../build) with target cadre_idl built.
# No network: SRC_DIR is a copy of the 0.10.2 sources you already have (a release tarball or
# `git archive 0.10.2` of a clone). See test/bench/README.md, "Leader RSS".
set -euo pipefail
if [[ $# -lt 1 || "$1" == -h || "$1" == --help ]]; then
  sed -n 2,9p "$0"
  exit $(( $# < 1 ? 2 : 0 ))
fi
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$1" && pwd)"
build="${2:-$here/../../build}"
patch_file="$here/../../deploy/patches/cyclonedds-0.10.2-whc-tkmap-unref.patch"
[[ -f "$src/src/core/ddsc/src/dds_whc.c" ]] || { echo "cyclone_whc_fix.sh: $src is not a Cyclone DDS source tree" >&2; exit 2; }
grep -q 'VERSION 0.10.2' "$src/CMakeLists.txt" || echo "cyclone_whc_fix.sh: warning: $src is not 0.10.2; the patch may not apply" >&2
lib="$build/idl/libcadre_idl.a"
[[ -f "$lib" ]] || { echo "cyclone_whc_fix.sh: $lib not found (build target cadre_idl first)" >&2; exit 2; }

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
build_ddsc() {  # $1: name, $2: 1 to patch
  cp -a "$src" "$work/$1-src"
  if [[ "$2" == 1 ]]; then (cd "$work/$1-src" && patch -p1 --quiet < "$patch_file"); fi
  cmake -S "$work/$1-src" -B "$work/$1" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBUILD_IDLC=OFF \
        -DBUILD_TESTING=OFF -DBUILD_EXAMPLES=OFF -DBUILD_DDSPERF=OFF -DENABLE_SSL=OFF \
        -DENABLE_SECURITY=OFF -DENABLE_SHM=OFF > "$work/$1.cmake.log"
  ninja -C "$work/$1" ddsc > "$work/$1.ninja.log"
  ln -sf libddsc.so.0 "$work/$1/lib/libddsc.so.0debian"   # the soname Debian's library has
}
build_ddsc as-is 0
build_ddsc patched 1

gcc -O1 -o "$work/dds_unregister_memory" "$here/dds_unregister_memory.c" -I"$build/idl" "$lib" -lddsc
export CYCLONEDDS_URI="file://$here/../../config/cyclonedds/loopback.xml"
for which in debian as-is patched; do
  for args in "tl unregister" "tl dispose" "volatile dispose"; do
    if [[ "$which" == debian ]]; then
      # shellcheck disable=SC2086
      line="$("$work/dds_unregister_memory" $args | tail -n 1)"
    else
      # shellcheck disable=SC2086
      line="$(LD_LIBRARY_PATH="$work/$which/lib" "$work/dds_unregister_memory" $args | tail -n 1)"
    fi
    echo "libddsc $which: $line"
  done
done
