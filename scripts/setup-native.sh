#!/usr/bin/env bash
# Install what the native (C) FMU builds and their tests need, after scripts/setup.sh. Idempotent.
#  1. zig's C compiler (PyPI ziglang, the version of fmu_packaging/native_toolchain.py) into .venv:
#     it compiles binaries/linux64 (glibc 2.17) and binaries/win64 (universal C runtime) from Linux.
#     Its first build of the C libraries takes about a minute and is cached in ~/.cache/gnt-fmu/zig.
#  2. wine64 (Debian's), for the test that runs the win64 DLL in a Windows host: detected by the files
#     the 64-bit loader loads (x86_64-unix/ntdll.so and x86_64-windows/ucrtbase.dll beside it), not by
#     a `wine` command, which may be a 32-bit-only or a dangling alternative.
#
#   setup-native.sh              install what is missing
#   setup-native.sh --find-wine  print the wine64 loader that runs 64-bit Windows programs (exit 1: none)
set -euo pipefail
cd "$(dirname "$0")/.."
here=scripts

zig_version() {         # the version ZIG_VERSION of the toolchain module, read without importing it
  sed -n 's/^ZIG_VERSION = "\([0-9.]*\)".*/\1/p' fmu_packaging/native_toolchain.py
}

find_wine() {
  local loader dir
  for loader in "${WINE64:-}" "$(command -v wine64 || true)" /usr/lib/wine/wine64 /usr/lib64/wine/wine64 \
                /opt/wine-stable/bin/wine64; do
    [ -n "$loader" ] && [ -x "$loader" ] || continue
    loader=$(readlink -f "$loader")
    for dir in /usr/lib/x86_64-linux-gnu/wine /usr/lib64/wine /usr/lib/wine \
               "$(dirname "$loader")/../lib64/wine" "$(dirname "$loader")/../lib/wine"; do
      if [ -f "$dir/x86_64-unix/ntdll.so" ] && [ -f "$dir/x86_64-windows/ucrtbase.dll" ]; then
        echo "$loader"
        return 0
      fi
    done
  done
  return 1
}

install_zig() {
  local py=.venv/bin/python want
  want=$(zig_version)
  if [ ! -x "$py" ]; then
    echo "setup-native: .venv is missing: run scripts/setup.sh first" >&2
    return 1
  fi
  if [ "$("$py" -m ziglang version 2>/dev/null || true)" = "$want" ]; then
    return 0
  fi
  echo "setup-native: installing zig's C compiler (PyPI ziglang==$want) into .venv" >&2
  "$py" -m pip install --quiet "ziglang==$want"
}

install_wine() {
  find_wine >/dev/null && return 0
  echo "setup-native: no 64-bit wine found: installing Debian's wine64 (the win64 DLL test's host)" >&2
  bash "$here/apt-install.sh" wine64
  find_wine >/dev/null || {
    echo "setup-native: wine64 is installed but its 64-bit loader or x86_64 DLLs were not found" >&2; return 1; }
}

case "${1:-}" in
  --find-wine) find_wine; exit $? ;;
  "") ;;
  *) echo "usage: setup-native.sh [--find-wine]" >&2; exit 2 ;;
esac
install_zig
install_wine
