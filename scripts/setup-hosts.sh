#!/usr/bin/env bash
# Install the non-Python FMI host the tests load GNTVehicle.fmu into: the Rust fmi-sim 0.7.0
# from crates.io (built with cargo; its FMI bindings need libclang). Idempotent: a matching
# fmi-sim on PATH or in ~/.cargo/bin is kept. The first build takes about 5 minutes.
set -euo pipefail
want=0.7.0
for exe in "$(command -v fmi-sim || true)" "$HOME/.cargo/bin/fmi-sim"; do
  [ -n "$exe" ] && [ -x "$exe" ] || continue
  version=$("$exe" --version 2>&1 || true)      # it prints its version on stderr, with a failing status
  case "$version" in *"fmi-sim $want"*) exit 0 ;; esac
done
cargo=$(command -v cargo || echo "$HOME/.cargo/bin/cargo")
if [ ! -x "$cargo" ]; then
  echo "setup-hosts: cargo not found: install Rust (rustup) to build the fmi-sim test host" >&2
  exit 1
fi
if ! libclang=$(bash "$(dirname "$0")/find-libclang.sh"); then
  echo "setup-hosts: no libclang (the C library bindgen loads) found: installing Debian's libclang-dev" >&2
  bash "$(dirname "$0")/apt-install.sh" libclang-dev
  libclang=$(bash "$(dirname "$0")/find-libclang.sh") || {
    echo "setup-hosts: libclang-dev is installed but no libclang.so* was found; set LIBCLANG_PATH" >&2; exit 1; }
fi
echo "setup-hosts: fmi-sim's bindgen will use $libclang" >&2
echo "setup-hosts: building fmi-sim $want with cargo (a few minutes, once per machine)" >&2
"$cargo" install fmi-sim --version "$want" --quiet
