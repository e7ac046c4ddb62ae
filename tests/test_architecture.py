"""The architecture's nevers (README "Layout"), each checked so that breaking one fails a test.

* import-linter contracts of pyproject.toml ``[tool.importlinter]``: one-way layers, models that never
  import FMI libraries, plots or the cross-check, the mechanics below their integration;
* importing the powertrain and the driver in a fresh interpreter loads no mechanics module;
* each FMU ships only the modules its model runs;
* import names equal folder names.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
PACKAGES = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]["root_packages"]


def test_import_contracts_hold():
    """lint-imports over the whole project: every contract kept (its report names a broken one)."""
    lint = Path(sys.executable).with_name("lint-imports")
    proc = subprocess.run([str(lint), "--config", str(ROOT / "pyproject.toml")], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "4 kept, 0 broken" in proc.stdout, proc.stdout


def test_a_broken_rule_is_reported(tmp_path):
    """The contracts can fail: in a copy of the project where the powertrain imports the mechanics and a
    mechanics module imports fmpy, lint-imports names both broken rules and exits 1."""
    import shutil

    for package in PACKAGES:
        shutil.copytree(ROOT / package, tmp_path / package, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy2(ROOT / "pyproject.toml", tmp_path)
    with open(tmp_path / "powertrain" / "model.py", "a") as f:
        f.write("\nfrom gnt_fmu import model as _mechanics  # noqa: E402,F401\n")
    with open(tmp_path / "gnt_fmu" / "dynamics.py", "a") as f:
        f.write("\nimport fmpy  # noqa: E402,F401\n")
    lint = Path(sys.executable).with_name("lint-imports")
    proc = subprocess.run([str(lint), "--config", str(tmp_path / "pyproject.toml"), "--no-cache"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300, env={**os.environ, "PYTHONPATH": str(tmp_path)})
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "powertrain.model -> gnt_fmu.model" in proc.stdout and "gnt_fmu.dynamics -> fmpy" in proc.stdout
    assert "2 kept, 2 broken" in proc.stdout, proc.stdout


MECHANICS = ("gnt_fmu.kinematics", "gnt_fmu.dynamics", "gnt_fmu.forces", "gnt_fmu.power", "gnt_fmu.model")


def test_powertrain_and_driver_load_no_mechanics():
    """In a fresh interpreter, the powertrain and the driver (models, files, variables) load no gnt_fmu module
    and no FMI library: they meet the mechanics only through FMU variables."""
    code = ("import sys, json\n"
            "import powertrain.model, powertrain.config, powertrain.variables, powertrain.quasistatic\n"
            "import gnt_driver.model, gnt_driver.config, gnt_driver.variables\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('gnt_fmu', 'fmpy', 'pythonfmu', 'matplotlib', 'cosim', 'fmu_packaging'))))")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == []
    mechanics = subprocess.run([sys.executable, "-c", "import sys, gnt_fmu.model; print(sorted(sys.modules))"],
                               cwd=ROOT, capture_output=True, text=True, timeout=60).stdout
    assert all(m in mechanics for m in MECHANICS)          # the check above would see them


def shipped_modules(fmu: Path) -> set[str]:
    """Project modules inside an FMU's resources (package copies are <package>_<tag>/)."""
    with zipfile.ZipFile(fmu) as z:
        tag = z.read("resources/slavemodule.txt").decode()[-12:]
        names = [n for n in z.namelist() if n.startswith("resources/") and n.endswith(".py") and f"_{tag}/" in n]
    return {n.removeprefix("resources/").replace(f"_{tag}/", ".", 1).removesuffix(".py").replace("/", ".")
            .removesuffix(".__init__") for n in names}


def test_each_fmu_ships_only_what_its_model_runs(fmus, pt_fmus, driver_fmu):
    vehicle, powertrain, driver = (shipped_modules(f) for f in (fmus["G1T"], pt_fmus["husky_24V"], driver_fmu))
    never = ("gnt_crosscheck", "gnt_plots", "gnt_cli", "cosim", "gnt_studies", "fmu_packaging.recipe")
    for shipped in (vehicle, powertrain, driver):
        assert not {m for m in shipped if m.startswith(never)}, shipped
        assert {"fmu_packaging.slave_base", "gnt_kit.config_files"} <= shipped
    assert {"gnt_fmu.dynamics", "gnt_fmu.integration", "fmu_packaging.gnt_vehicle_slave"} <= vehicle
    assert not {m for m in vehicle if m.startswith(("powertrain", "gnt_driver"))}
    assert "powertrain.control" in powertrain and not {m for m in powertrain if m.startswith(("gnt_fmu", "gnt_driver"))}
    assert "gnt_driver.model" in driver and not {m for m in driver if m.startswith(("gnt_fmu", "powertrain"))}


def test_import_names_equal_folder_names():
    """Every package setuptools installs is the folder of the same name (no package-dir mapping)."""
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert "package-dir" not in setuptools
    for package in setuptools["packages"]:
        assert (ROOT / package.replace(".", "/") / "__init__.py").is_file(), package
    assert set(PACKAGES) == {p for p in setuptools["packages"] if "." not in p}
    assert not (ROOT / "build" / "__init__.py").exists()       # build/ holds C sources, not a package


def test_readme_layout_matches_the_tree():
    """README "Layout": one row per top-level folder of the project, and every such folder has a row."""
    import re

    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Layout\n"):]
    listed = {name for row in section.splitlines() if row.startswith("| `")
              for name in re.findall(r"`([\w.]+)/`", row.split("|")[1])}
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True).stdout.split()
    folders = {path.split("/")[0] for path in tracked if "/" in path and not path.startswith(".")}
    assert listed == folders
