#!/usr/bin/env bash
# dds_unregister_memory.sh [BUILD_DIR]: builds dds_unregister_memory.c against the build tree's
# generated IDL types and runs it for transient-local and volatile writers (Cyclone DDS on the
# project's loopback config, domain 0 of lo only). See test/bench/README.md, "Leader RSS".
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-$here/../../build}"
lib="$build/idl/libcadre_idl.a"
[[ -f "$lib" ]] || { echo "dds_unregister_memory.sh: $lib not found (build target cadre_idl first)" >&2; exit 2; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
gcc -O1 -o "$out/dds_unregister_memory" "$here/dds_unregister_memory.c" -I"$build/idl" "$lib" -lddsc
export CYCLONEDDS_URI="file://$here/../../config/cyclonedds/loopback.xml"
for args in "tl unregister" "tl dispose" "tl dispose reader" "tl keep" "volatile dispose" "volatile dispose reader"; do
  # shellcheck disable=SC2086
  "$out/dds_unregister_memory" $args | tail -n 1
done
