"""tools/check_system.sh, the first thing `make setup` runs: each system dependency found, or
installed with apt-get where it can be, or one line naming the one command to run.

A library or command is hidden from the check by pointing its probe at a name that does not
exist (the SEACABIN_CHECK_* variables); installing is tried with a stand-in apt-get that
records its arguments and puts the missing command on PATH, as the real package would.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "tools" / "check_system.sh"


def _present(tmp_path: Path) -> dict[str, str]:
    """Probes that find what they look for on any machine, for the tests that hide one."""
    driver = tmp_path / "dri" / "swrast_dri.so"
    driver.parent.mkdir(exist_ok=True)
    driver.touch()
    return {
        "PYTHON": sys.executable,
        "SEACABIN_CHECK_LIBS": "libc.so.6=libc6",
        "SEACABIN_CHECK_DRI": str(driver),
        "SEACABIN_CHECK_COMMANDS": "sh=dash",
    }


def _check(tmp_path: Path, **env: str) -> subprocess.CompletedProcess:
    full = {**os.environ, "SEACABIN_SYSTEM_INSTALL": "0", **env}
    return subprocess.run(
        ["bash", str(SCRIPT)], capture_output=True, text=True, timeout=60, env=full, cwd=tmp_path
    )


def test_this_machine_has_everything(tmp_path):
    if not all(shutil.which(c) for c in ("python3.11", "Xvfb", "node", "npm")):
        if os.environ.get("CI"):
            pytest.fail("CI installs every system package (.ci/run)")
        pytest.skip("this machine lacks a system package")
    proc = _check(tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "all present" in proc.stdout


def test_a_hidden_library_is_named_with_the_command_that_installs_it(tmp_path):
    libs = "libc.so.6=libc6 libEGL-hidden.so.1=libegl1"
    proc = _check(tmp_path, **{**_present(tmp_path), "SEACABIN_CHECK_LIBS": libs})
    assert proc.returncode == 1
    assert proc.stderr.strip().splitlines() == [
        "system: missing libegl1; run: sudo apt-get install -y libegl1"
    ]


def test_a_hidden_driver_python_and_command_are_named_together(tmp_path):
    proc = _check(
        tmp_path,
        PYTHON="python3.11-hidden",
        SEACABIN_CHECK_LIBS="libc.so.6=libc6",
        SEACABIN_CHECK_DRI=str(tmp_path / "nodri" / "*_dri.so"),
        SEACABIN_CHECK_COMMANDS="node-hidden=nodejs sh=dash",
    )
    assert proc.returncode == 1
    (line,) = proc.stderr.strip().splitlines()
    wanted = "python3.11 python3.11-venv libgl1-mesa-dri nodejs"
    assert line == f"system: missing {wanted}; run: sudo apt-get install -y {wanted}"


def test_what_is_missing_is_installed_when_it_can_be(tmp_path):
    if os.geteuid() != 0:
        pytest.skip("installing is tried as root (or with sudo -n), this runs as a user")
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    calls = tmp_path / "apt-calls"
    fake_apt = tmp_path / "apt-get"
    fake_apt.write_text(
        "#!/bin/sh\n"
        f'echo "$@" >> {calls}\n'
        # the package "fake-tool" provides the command fake-tool
        f'case "$*" in *install*fake-tool*) printf "#!/bin/sh\\n" > {bin_dir}/fake-tool; '
        f"chmod +x {bin_dir}/fake-tool;; esac\n"
    )
    fake_apt.chmod(0o755)
    proc = _check(
        tmp_path,
        **{**_present(tmp_path), "SEACABIN_CHECK_COMMANDS": "fake-tool=fake-tool"},
        SEACABIN_SYSTEM_INSTALL="1",
        SEACABIN_APT_GET=str(fake_apt),
        PATH=f"{bin_dir}:{os.environ['PATH']}",
    )
    assert proc.returncode == 0, proc.stderr
    assert calls.read_text().splitlines() == ["update -qq", "install -y -qq fake-tool"]
    assert proc.stdout.strip().splitlines()[-1] == "system: installed fake-tool"


def test_a_failed_install_stops_with_the_command(tmp_path):
    if os.geteuid() != 0:
        pytest.skip("installing is tried as root (or with sudo -n), this runs as a user")
    proc = _check(
        tmp_path,
        **{**_present(tmp_path), "SEACABIN_CHECK_COMMANDS": "fake-tool=fake-tool"},
        SEACABIN_SYSTEM_INSTALL="1",
        SEACABIN_APT_GET="false",
    )
    assert proc.returncode == 1
    assert proc.stderr.strip().splitlines()[-1] == (
        "system: apt-get could not install fake-tool; run: sudo apt-get install -y fake-tool"
    )
