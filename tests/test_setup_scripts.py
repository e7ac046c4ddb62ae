"""The set-up scripts' decisions, checked against fake machines: libclang is detected by the names
bindgen loads (a bare Debian has only the C++ libclang-cpp, which bindgen cannot use), and the
README lists every tool the tests use with the script that installs it."""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FIND = ROOT / "scripts" / "find-libclang.sh"


def find_libclang(tmp_path, cache_lines, files=()):
    """Run the detection with a fake `ldconfig -p` and a fake file tree (no real directories searched)."""
    root = tmp_path / "root"
    for name in files:
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"\x7fELF")
    lines = []
    for name in cache_lines:
        path = root / "cache" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"\x7fELF")
        lines.append(f"\t{name} (libc6,x86-64) => {path}")
    cache = tmp_path / "ldconfig.txt"
    cache.write_text(f"{len(lines)} libs found in cache `/etc/ld.so.cache'\n" + "\n".join(lines) + "\n")
    env = {k: v for k, v in os.environ.items() if k not in ("LIBCLANG_PATH", "LD_LIBRARY_PATH")}
    env["LIBCLANG_SEARCH_ROOT"] = str(root)
    env["PATH"] = "/usr/bin:/bin"                       # no llvm-config
    proc = subprocess.run(["bash", str(FIND), str(cache)], capture_output=True, text=True, env=env, timeout=60)
    return proc.returncode, proc.stdout.strip()


def test_bare_debian_with_only_libclang_cpp_has_no_libclang(tmp_path):
    """What a fresh Debian 12 image had: libclang-cpp.so.14 (the C++ interface) and nothing bindgen loads."""
    status, found = find_libclang(tmp_path, ["libclang-cpp.so.14"], ["usr/lib/x86_64-linux-gnu/libclang-cpp.so.14"])
    assert status == 1 and found == ""


@pytest.mark.parametrize("cache, files, expected", [
    (["libclang-14.so.1"], [], "cache/libclang-14.so.1"),                      # Debian's libclang1-14
    (["libclang-cpp.so.14", "libclang.so.1"], [], "cache/libclang.so.1"),
    ([], ["usr/lib/llvm-14/lib/libclang.so"], "usr/lib/llvm-14/lib/libclang.so"),   # libclang-14-dev
    ([], ["usr/lib/x86_64-linux-gnu/libclang-cpp.so.14", "usr/lib/x86_64-linux-gnu/libclang-14.so.14"],
     "usr/lib/x86_64-linux-gnu/libclang-14.so.14"),
])
def test_libclang_that_bindgen_loads_is_found(tmp_path, cache, files, expected):
    status, found = find_libclang(tmp_path, cache, files)
    assert status == 0 and found == str(tmp_path / "root" / expected)


def test_a_stale_cache_entry_does_not_count(tmp_path):
    cache = tmp_path / "ldconfig.txt"
    cache.write_text("\tlibclang.so.1 (libc6,x86-64) => /nonexistent/libclang.so.1\n")
    env = {**os.environ, "LIBCLANG_SEARCH_ROOT": str(tmp_path / "empty"), "PATH": "/usr/bin:/bin"}
    env.pop("LIBCLANG_PATH", None)
    env.pop("LD_LIBRARY_PATH", None)
    proc = subprocess.run(["bash", str(FIND), str(cache)], capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode == 1


def test_find_pythons_lists_interpreters_once(tmp_path):
    fake = tmp_path / "pyenv" / "versions"
    real = subprocess.run(["bash", "-c", "command -v python3"], capture_output=True, text=True).stdout.strip()
    for version in ("3.11.9", "3.12.4"):
        (fake / version / "bin").mkdir(parents=True)
        (fake / version / "bin" / "python3").symlink_to(real)
    env = {**os.environ, "PYENV_ROOT": str(tmp_path / "pyenv")}
    proc = subprocess.run(["bash", str(ROOT / "scripts" / "find-pythons.sh")], capture_output=True, text=True,
                          env=env, timeout=60)
    listed = proc.stdout.splitlines()
    assert proc.returncode == 0 and len(listed) == len(set(os.path.realpath(p) for p in listed))
    assert str(fake / "3.12.4" / "bin" / "python3") not in listed      # the same interpreter is listed once


def test_readme_lists_every_test_tool_with_its_install_script():
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("### Tools the tests use"):]
    section = section[:section.index("\n## ", 1)] if "\n## " in section[1:] else section
    for tool, script in (("fmi-sim", "scripts/setup-hosts.sh"), ("libclang-dev", "scripts/setup-hosts.sh"),
                         ("cargo", "rustup"), ("C compiler", "gcc"), ("second Python", "scripts/setup-hosts.sh"),
                         ("valgrind", "valgrind")):
        assert tool in section and script in section, (tool, script)
    for script in ("setup.sh", "setup-hosts.sh", "find-libclang.sh", "find-pythons.sh", "apt-install.sh"):
        assert (ROOT / "scripts" / script).is_file()
