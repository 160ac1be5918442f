"""The README's Python example runs as written: from the source tree (its paths are the bundled files),
with the `run.tlog` it reads written first by `tandem run`, as the README's own commands do."""
import os
import re
import shutil
import subprocess
import sys

from conftest import SOURCE, run_cli


def readme_python_block() -> str:
    text = (SOURCE / "README.md").read_text()
    section = text[text.index("\n## Python"):]
    m = re.search(r"```python\n(.*?)```", section, re.S)
    assert m, "README: no python block in the Python section"
    return m.group(1)


def test_the_readme_python_example_runs_as_written(tmp_path, tandem_cli):
    code = readme_python_block()
    work = tmp_path / "repo"
    shutil.copytree(SOURCE / "params", work / "params")
    shutil.copytree(SOURCE / "data", work / "data")
    run_cli(tandem_cli, "run", "--params", str(work / "params/fsm/default_knee.json"), "--backend", "sim",
            "--duration", "1", "--log", str(work / "run.tlog"))
    r = subprocess.run([sys.executable, "-c", code], cwd=str(work), env=dict(os.environ), capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert len(lines) == 2, r.stdout
    # the CLME preset on the BTK trial, prosthetic left: the golden replay's knee RMSE
    assert lines[1].startswith("17.585"), lines[1]
