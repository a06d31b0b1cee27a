"""Shared fixtures of the ampc Python tests: where the sources and the ampc command are.

CTest (python/CMakeLists.txt) sets PYTHONPATH to the build tree's package, AMPC_EXE and
AMPC_SOURCE_DIR; run by hand from the repository root the defaults are the release
preset's build:  PYTHONPATH=build/release/python /usr/bin/python3 -m pytest python/tests
"""

import os
import pathlib
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(
    os.environ.get("AMPC_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
AMPC_EXE = pathlib.Path(
    os.environ.get("AMPC_EXE", SOURCE_DIR / "build" / "release" / "studies" / "ampc"))


@pytest.fixture(scope="session")
def source_dir():
    return SOURCE_DIR


@pytest.fixture(scope="session")
def ampc_cli():
    """Runs the `ampc` command; returns the CompletedProcess (check=True)."""
    if not AMPC_EXE.exists():
        pytest.fail(f"the ampc command is not built at {AMPC_EXE} (set AMPC_EXE)")

    def run(*args):
        return subprocess.run([str(AMPC_EXE), *map(str, args)], check=True,
                              capture_output=True, text=True)

    return run
