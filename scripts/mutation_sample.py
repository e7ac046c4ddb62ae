"""Which mutants scripts/mutation.sh runs, and the score it reports.

Every mutant of the powertrain modules and of the summary, and a deterministic one-in-three sample of
the mechanics modules' mutants (dynamics, forces, power: every third by name; their tests run the
integrations and cost about ten times more per mutant). ``--all`` selects every mutant.

    python scripts/mutation_sample.py [--all]      # the names, one per line
    python scripts/mutation_sample.py --mechanics  # the mechanics' sample only
    python scripts/mutation_sample.py --score      # counts per module and the score of the selection
"""
from __future__ import annotations

import collections
import subprocess
import sys
from pathlib import Path

MECHANICS = ("gnt_fmu.dynamics", "gnt_fmu.forces", "gnt_fmu.power")
MUTMUT = str(Path(sys.executable).with_name("mutmut"))


def results() -> dict[str, str]:
    """Mutant name -> status ('killed', 'survived', 'timeout', 'no tests', 'not checked', ...)."""
    text = subprocess.run([MUTMUT, "results", "--all", "true"], capture_output=True, text=True, check=True).stdout
    return dict(line.strip().split(": ", 1) for line in text.splitlines() if ": " in line)


def selection(names, every_mechanics_mutant: bool = False) -> list[str]:
    mechanics = sorted(n for n in names if n.startswith(MECHANICS))
    sample = set(mechanics if every_mechanics_mutant else mechanics[::3])
    return [n for n in sorted(names) if not n.startswith(MECHANICS) or n in sample]


def score(status: dict[str, str], names: list[str]) -> str:
    per_module = collections.defaultdict(collections.Counter)
    for name in names:
        per_module[name.split(".x")[0]][status[name]] += 1
    lines = [f"{module:28s} " + ", ".join(f"{k} {v}" for k, v in sorted(c.items()))
             for module, c in sorted(per_module.items())]
    total = collections.Counter(status[n] for n in names)
    caught = total["killed"] + total["timeout"]
    lines.append(f"score: {caught} of {len(names)} mutants killed or timed out ({100 * caught / len(names):.1f} %); "
                 f"{total['survived']} survived, {total['no tests']} without a test")
    return "\n".join(lines)


def main(argv) -> int:
    status = results()
    names = selection(status, "--all" in argv)
    if "--mechanics" in argv:
        names = [n for n in names if n.startswith(MECHANICS)]
    print(score(status, names) if "--score" in argv else "\n".join(names))
    if "--score" in argv and all(status[n] == "no tests" for n in names):
        print("no test reached a mutant: the tests imported the unmutated sources (a stale mutants/ folder "
              "without tests/? remove mutants/ and rerun)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
