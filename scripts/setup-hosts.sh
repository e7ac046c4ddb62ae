#!/usr/bin/env bash
# Install the FMI hosts the tests load the FMUs into, besides this project's FMPy. Idempotent.
#  1. The Rust fmi-sim 0.7.0 from crates.io (a non-Python host), built with cargo; its FMI bindings
#     need libclang (the C library bindgen loads, scripts/find-libclang.sh), installed from Debian's
#     libclang-dev when missing. A matching fmi-sim on PATH or in ~/.cargo/bin is kept. The first
#     build takes about 5 minutes.
#  2. A Python host of another minor version (the version-mismatch test): a venv in
#     .hosts/python-other with fmpy, numpy and scipy from PyPI, made from the first python3.X on
#     PATH or under pyenv whose minor version differs from .venv's. Where the machine has none, the
#     test skips and names the missing Python.
#  3. valgrind (Debian), for the exit-time memory check, when missing.
set -euo pipefail
cd "$(dirname "$0")/.."
here=scripts

install_fmi_sim() {
  local want=0.7.0 exe version cargo libclang
  for exe in "$(command -v fmi-sim || true)" "$HOME/.cargo/bin/fmi-sim"; do
    [ -n "$exe" ] && [ -x "$exe" ] || continue
    version=$("$exe" --version 2>&1 || true)      # it prints its version on stderr, with a failing status
    case "$version" in *"fmi-sim $want"*) return 0 ;; esac
  done
  cargo=$(command -v cargo || echo "$HOME/.cargo/bin/cargo")
  if [ ! -x "$cargo" ]; then
    echo "setup-hosts: cargo not found: install Rust (rustup) to build the fmi-sim test host" >&2
    return 1
  fi
  if ! libclang=$(bash "$here/find-libclang.sh"); then
    echo "setup-hosts: no libclang (the C library bindgen loads) found: installing Debian's libclang-dev" >&2
    bash "$here/apt-install.sh" libclang-dev
    libclang=$(bash "$here/find-libclang.sh") || {
      echo "setup-hosts: libclang-dev is installed but no libclang.so* was found; set LIBCLANG_PATH" >&2; return 1; }
  fi
  echo "setup-hosts: fmi-sim's bindgen will use $libclang" >&2
  echo "setup-hosts: building fmi-sim $want with cargo (a few minutes, once per machine)" >&2
  "$cargo" install fmi-sim --version "$want" --quiet
}

install_other_python() {
  local target=.hosts/python-other ours candidate
  ours=$(.venv/bin/python -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')
  if [ -x "$target/bin/python" ] && "$target/bin/python" -c 'import fmpy, numpy, scipy' 2>/dev/null; then
    return 0
  fi
  local next="3.$(( ${ours#3.} + 1 ))"      # the next minor first (the host users move to), then any other
  for candidate in $(bash "$here/find-pythons.sh" | while read -r exe; do
                       v=$("$exe" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')
                       [ "$v" = "$ours" ] && continue
                       [ "$v" = "$next" ] && echo "0 $exe" || echo "1 $exe"; done | sort -s -k1,1 | cut -d' ' -f2); do
    echo "setup-hosts: a Python host of another minor version: $candidate -> $target (fmpy, numpy, scipy)" >&2
    rm -rf "$target"
    "$candidate" -m venv "$target" && "$target/bin/python" -m pip install --quiet fmpy numpy scipy && return 0
    echo "setup-hosts: could not set up $target from $candidate" >&2
    rm -rf "$target"
    return 1
  done
  echo "setup-hosts: no Python 3 of a minor version other than $ours found; the version-mismatch test will skip" >&2
}

install_valgrind() {          # the exit-time use-after-free test runs a Python host under memcheck
  command -v valgrind >/dev/null 2>&1 || bash "$here/apt-install.sh" valgrind
}

install_fmi_sim
install_other_python
install_valgrind
