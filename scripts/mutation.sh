#!/usr/bin/env bash
# Mutation score of the physics and energy-accounting modules ([tool.mutmut] in pyproject.toml).
#   bash scripts/mutation.sh          # powertrain and summary fully, mechanics one mutant in three (~15 min)
#   bash scripts/mutation.sh --all    # every mutant (several hours on two cores)
# Sets up .venv with the mutation extra, generates the mutants (mutants/, resumable), runs the selection
# (scripts/mutation_sample.py) on every core and prints the counts per module, the score and the
# surviving mutants (`.venv/bin/mutmut show NAME` gives a mutant's diff).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/python -m pip install --quiet -e ".[test,mutation]"
.venv/bin/mutmut print-time-estimates > mutants-estimates.log 2>&1    # generates the mutants and the stats
# shellcheck disable=SC2046
.venv/bin/mutmut run --max-children "$(nproc)" $(.venv/bin/python scripts/mutation_sample.py "$@") \
    > mutants-run.log 2>&1 || { tail -20 mutants-run.log; exit 1; }
.venv/bin/python scripts/mutation_sample.py --score "$@"
.venv/bin/mutmut results | grep -E "survived|no tests" || true
