#!/usr/bin/env bash
# Set up, then run the whole test suite (pytest arguments pass through).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/setup-hosts.sh        # the Rust FMI host of the non-Python-host tests
bash scripts/setup-native.sh       # zig (the native FMUs' compiler) and wine64 (the win64 DLL tests)
exec .venv/bin/python -m pytest "$@"
