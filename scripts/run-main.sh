#!/usr/bin/env bash
# Set up, then run the main job: the default co-simulation scenario (the field G2T on the
# Husky-like 24 V powertrain, a driver following a cycle and a route) -> results/
# (results.csv, summary.json, PNG plots, the FMUs it built).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/gnt-cosim run -o "${1:-results}"
