#!/usr/bin/env bash
# Print the Python 3 interpreters (>= 3.8) this machine has, one path per line: python3.X on PATH,
# then pyenv's versions under $PYENV_ROOT (default ~/.pyenv).
set -uo pipefail
seen=" "
emit() {
  local exe=$1 real
  [ -x "$exe" ] || return 0
  real=$(readlink -f "$exe")
  case "$seen" in *" $real "*) return 0 ;; esac
  "$exe" -c 'import sys, venv; sys.exit(0 if sys.version_info >= (3, 8) else 1)' 2>/dev/null || return 0
  seen="$seen$real "
  echo "$exe"
}
for minor in 8 9 10 11 12 13 14; do
  emit "$(command -v "python3.$minor" 2>/dev/null || true)"
done
for exe in "${PYENV_ROOT:-$HOME/.pyenv}"/versions/3.*/bin/python3; do
  emit "$exe"
done
