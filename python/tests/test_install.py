"""`cmake --install` puts the package where the interpreter looks under the prefix, and the installed
package runs from there alone: compiled module, pure-Python files, parameter files from
<prefix>/share/tandem (no source or build tree on the path)."""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest


def cache(binary_dir, key):
    text = (Path(binary_dir) / "CMakeCache.txt").read_text()
    m = re.search(rf"^{key}:[A-Z]+=(.*)$", text, re.M)
    return m.group(1) if m else None


@pytest.fixture(scope="module")
def binary_dir():
    b = os.environ.get("TANDEM_BINARY_DIR")
    if not b or not (Path(b) / "CMakeCache.txt").exists():
        pytest.skip("TANDEM_BINARY_DIR not given")
    return b


def test_install_dir_is_on_the_interpreters_path_for_the_default_prefix(binary_dir):
    rel = cache(binary_dir, "TANDEM_PYTHON_INSTALL_DIR")
    prefix = cache(binary_dir, "CMAKE_INSTALL_PREFIX")
    assert rel
    # what the interpreter itself searches for that prefix (site.getsitepackages for it)
    import site
    want = [os.path.normpath(p) for p in site.getsitepackages([prefix])] + [
        os.path.normpath(p) for p in sys.path]
    assert os.path.normpath(os.path.join(prefix, rel)) in want, (prefix, rel)


def test_installed_package_runs_alone(binary_dir, tmp_path):
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", binary_dir, "--prefix", str(prefix)], check=True, capture_output=True,
                   timeout=300)
    rel = cache(binary_dir, "TANDEM_PYTHON_INSTALL_DIR")
    pkg = prefix / rel / "tandem"
    assert (pkg / "__init__.py").exists() and (pkg / "__init__.pyi").exists() and (pkg / "osl.py").exists()
    assert list(pkg.glob("_tandem*.so"))
    code = ("import tandem, sys; c = tandem.load_controller('params/fsm/default_knee.json'); "
            "assert tandem.__file__.startswith(sys.argv[1]), tandem.__file__; "
            "print(c.method, c.params_path)")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(prefix / rel)  # the prefix is temporary: point at it as a site dir would
    r = subprocess.run([sys.executable, "-c", code, str(pkg)], env=env, cwd=str(tmp_path), capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    method, params = r.stdout.split()
    assert method == "fsm" and params.startswith(str(prefix / "share" / "tandem" / "params"))


def test_installed_c_example_builds_with_pkg_config_alone(binary_dir, tmp_path):
    import shutil
    if not shutil.which("cc") or not shutil.which("pkg-config"):
        pytest.skip("cc or pkg-config missing")
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", binary_dir, "--prefix", str(prefix)], check=True, capture_output=True,
                   timeout=300)
    pcdir = next(prefix.glob("lib*/pkgconfig"))
    env = dict(os.environ, PKG_CONFIG_PATH=str(pcdir))
    flags = subprocess.run(["pkg-config", "--cflags", "--libs", "tandem_capi"], env=env, capture_output=True,
                           text=True, check=True).stdout.split()
    assert any(f.startswith("-I" + str(prefix)) for f in flags)
    src_c = prefix / "share" / "tandem" / "examples" / "capi" / "example.c"
    exe = tmp_path / "example"
    libdir = next(f[2:] for f in flags if f.startswith("-L"))
    subprocess.run(["cc", "-std=c99", str(src_c), *flags, "-lm", f"-Wl,-rpath,{libdir}", "-o", str(exe)],
                   check=True, capture_output=True, timeout=120)
    params = prefix / "share" / "tandem" / "params" / "clme" / "vallery2009_level.json"
    r = subprocess.run([str(exe), str(params), "1500"], capture_output=True, text=True, timeout=60, cwd=str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.splitlines()) == 1500 and "final supervisor mode: active" in r.stderr
