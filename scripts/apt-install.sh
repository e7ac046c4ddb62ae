#!/usr/bin/env bash
# Install Debian packages (as root, or through sudo), quietly; fails with the package names.
#   apt-install.sh PACKAGE...
set -euo pipefail
[ "$#" -gt 0 ] || exit 0
sudo=""
[ "$(id -u)" = 0 ] || sudo=sudo
if ! { $sudo apt-get update -qq && $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >/dev/null; }; then
  echo "apt-install: could not install $*" >&2
  exit 1
fi
