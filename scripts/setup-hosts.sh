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
if ! ldconfig -p 2>/dev/null | grep -q 'libclang'; then
  echo "setup-hosts: installing Debian's libclang-dev (needed to build fmi-sim)" >&2
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libclang-dev >/dev/null
  else
    sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libclang-dev >/dev/null
  fi
fi
echo "setup-hosts: building fmi-sim $want with cargo (a few minutes, once per machine)" >&2
"$cargo" install fmi-sim --version "$want" --quiet
