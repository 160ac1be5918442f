"""Shared fixtures of the Python tests (run by ctest as python.<file>, tests/CMakeLists.txt).

The environment ctest sets: PYTHONPATH (the build tree's package), TANDEM_SOURCE_DIR (bundled files),
TANDEM_CLI (the tandem program), TANDEM_CAPI_LIB and TANDEM_CAPI_LAYOUT (the C ABI), TANDEM_OSL_DIR
(the Open Source Leg's source, optional). A test that needs one that is missing is skipped."""
import os
import subprocess
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("TANDEM_SOURCE_DIR", Path(__file__).resolve().parents[2]))


def src(rel: str) -> str:
    """A file of the source tree (bundled data and parameter files)."""
    return str(SOURCE / rel)


@pytest.fixture(scope="session")
def tandem_cli() -> str:
    p = os.environ.get("TANDEM_CLI")
    if not p or not Path(p).exists():
        pytest.skip("TANDEM_CLI (the tandem program) not given")
    return p


def run_cli(cli: str, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    r = subprocess.run([cli, *args], capture_output=True, text=True, timeout=300)
    if check and r.returncode != 0:
        raise AssertionError(f"tandem {' '.join(args)} exited {r.returncode}: {r.stderr}")
    return r
