#!/usr/bin/env bash
# Mutation score of the physics and energy-accounting modules ([tool.mutmut] in pyproject.toml).
#   bash scripts/mutation.sh          # powertrain and summary fully, mechanics one mutant in three (~30 min)
#   bash scripts/mutation.sh --all    # every mutant (several hours on two cores)
# Sets up .venv with the mutation extra, then on every core: mutmut generates the mutants (mutants/,
# resumable) and runs every powertrain and summary mutant, then the mechanics' one-in-three sample
# (scripts/mutation_sample.py); prints the counts per module, the score and the surviving mutants
# (`.venv/bin/mutmut show NAME` gives a mutant's diff).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/python -m pip install --quiet -e ".[test,mutation]"
run() { .venv/bin/mutmut run --max-children "$(nproc)" "$@" >> mutants-run.log 2>&1 || { tail -20 mutants-run.log; exit 1; }; }
: > mutants-run.log
if [[ "${1:-}" == "--all" ]]; then
    run
else
    run 'powertrain.*' 'cosim.summary.*'                     # also generates the mutants and the test map
    # shellcheck disable=SC2046
    run $(.venv/bin/python scripts/mutation_sample.py --mechanics)
fi
.venv/bin/python scripts/mutation_sample.py --score "$@"
.venv/bin/mutmut results | grep -E "survived|no tests" || true
