#!/usr/bin/env bash
# Mutation score of the physics and energy-accounting modules ([tool.mutmut] in pyproject.toml):
# sets up .venv with the mutation extra, runs mutmut on both cores (about 30 minutes here; it resumes
# where it stopped), prints the counts and the surviving mutants. Arguments pass to `mutmut run`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/python -m pip install --quiet -e ".[test,mutation]"
.venv/bin/mutmut run --max-children "$(nproc)" "$@" > mutants-run.log 2>&1 || { tail -20 mutants-run.log; exit 1; }
.venv/bin/python - <<'PY'
import json
stats = json.load(open("mutants/mutmut-cicd-stats.json"))
killed, total = stats["killed"], stats["total"]
print(json.dumps(stats))
print(f"mutation score: {killed} / {total - stats.get('skipped', 0)} killed")
PY
.venv/bin/mutmut results
