#!/usr/bin/env bash
# Print the libclang that bindgen (through clang-sys, runtime loading) would load, or exit 1.
# clang-sys looks for the C API library named libclang.so, libclang-*.so, libclang.so.* or
# libclang-*.so.* and skips the C++ library libclang-cpp.so.* (present on a bare Debian image
# without libclang-dev, and not what bindgen needs). It searches $LIBCLANG_PATH, the
# llvm-config prefix, $LD_LIBRARY_PATH and /usr/lib*, /usr/lib*/*, /usr/lib*/*/*, /usr/local/lib*...
# This script checks the same names in the same places and in the loader cache.
#   find-libclang.sh [LDCONFIG_OUTPUT]   LDCONFIG_OUTPUT: a file with `ldconfig -p` output
#                                        (default: run ldconfig -p); tests pass a fake one.
# $LIBCLANG_SEARCH_ROOT prefixes the directory patterns (tests point it at a fake tree).
set -uo pipefail
is_libclang() {            # the file names clang-sys accepts
  case "$1" in
    *-cpp.*) return 1 ;;
    libclang.so | libclang-*.so | libclang.so.* | libclang-*.so.*) return 0 ;;
    *) return 1 ;;
  esac
}
candidates() {
  if [ -n "${1:-}" ]; then cat "$1"; else ldconfig -p 2>/dev/null; fi | awk -F'=> ' 'NF == 2 {print $2}'
  local root=${LIBCLANG_SEARCH_ROOT:-}
  local dirs=()
  [ -n "${LIBCLANG_PATH:-}" ] && dirs+=("$LIBCLANG_PATH")
  if [ -z "$root" ] && command -v llvm-config >/dev/null 2>&1; then
    dirs+=("$(llvm-config --prefix)/lib")
  fi
  [ -n "${LD_LIBRARY_PATH:-}" ] && IFS=: read -r -a ld <<< "$LD_LIBRARY_PATH" && dirs+=("${ld[@]}")
  shopt -s nullglob
  dirs+=("$root"/usr/lib* "$root"/usr/lib*/* "$root"/usr/lib*/*/* "$root"/usr/local/lib* "$root"/usr/local/lib*/*)
  for d in "${dirs[@]}"; do
    [ -d "$d" ] || continue
    for f in "$d"/libclang*; do echo "$f"; done
  done
}
while IFS= read -r path; do
  if is_libclang "$(basename "$path")" && [ -e "$path" ]; then echo "$path"; exit 0; fi
done < <(candidates "${1:-}")
exit 1
