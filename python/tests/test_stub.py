"""The type stub tandem/__init__.pyi is what scripts/make_python_stub.py generates from the built module
(so it names every public class, method and function with its current signature)."""
import subprocess
import sys
from pathlib import Path

import tandem
from conftest import src


def test_stub_is_current():
    want = subprocess.run([sys.executable, src("scripts/make_python_stub.py")], capture_output=True, text=True, check=True,
                          timeout=120).stdout
    have = Path(src("python/tandem/__init__.pyi")).read_text()
    assert have == want, "regenerate: PYTHONPATH=build/python python3 scripts/make_python_stub.py > python/tandem/__init__.pyi"


def test_stub_names_every_public_name():
    have = Path(src("python/tandem/__init__.pyi")).read_text()
    missing = [n for n in tandem.__all__ if f"def {n}(" not in have and f"class {n}" not in have
               and f"{n}:" not in have]
    assert missing == []
    compile(have, "__init__.pyi", "exec")  # valid Python syntax
