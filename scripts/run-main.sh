#!/usr/bin/env bash
# Set up, then run the main job: the default field scenario (Husky-like tractor with two
# trailers: accelerate, cruise with a weave, regenerative braking) -> results/ (CSV, JSON, PNG).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
out=${1:-results}
drive="np.where(t < 20, 4.0, np.where(t < 42, 2.95, -2.0))"
.venv/bin/gnt-sim husky_G2T \
  --tau-r "$drive + 0.25*np.sin(0.25*t)" --tau-l "$drive - 0.25*np.sin(0.25*t)" \
  --t-end 46 --dt-out 0.05 -o "$out/field_run.csv"
