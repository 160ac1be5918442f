"""fit_clme from Python is `tandem fit clme`: the same manifest gives the same parameter file numbers."""
import json

import numpy as np
import pytest

import tandem
from conftest import run_cli, src

MANIFEST = src("data/schreiber2019_subset/manifest.json")


def numbers(x, path=""):
    """Every number of a JSON value with its path (lists and objects flattened)."""
    if isinstance(x, dict):
        for k, v in x.items():
            yield from numbers(v, f"{path}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from numbers(v, f"{path}[{i}]")
    elif isinstance(x, (int, float)) and not isinstance(x, bool):
        yield path, float(x)


def test_fit_clme_equals_the_program(tandem_cli, tmp_path):
    fit = tandem.fit_clme(MANIFEST, prosthetic_side="right")
    assert fit.K.shape == (2, 4) and np.all(np.isfinite(fit.K))
    assert sorted(set(fit.subjects)) == sorted({t["subject"] for t in json.load(open(MANIFEST))["trials"]})
    assert fit.cross_validation is not None and fit.cross_validation["scheme"] == "leave-one-subject-out"
    py_file, cli_file = tmp_path / "py.json", tmp_path / "cli.json"
    fit.save(str(py_file))
    with pytest.raises(tandem.DataError, match="exists"):
        fit.save(str(py_file))
    run_cli(tandem_cli, "fit", "clme", "--manifest", MANIFEST, "--prosthetic-side", "right", "--output", str(cli_file))
    a, b = json.loads(py_file.read_text()), json.loads(cli_file.read_text())
    na, nb = dict(numbers(a["mapping"])), dict(numbers(b["mapping"]))
    assert na.keys() == nb.keys() and len(na) >= 8
    for k in na:
        assert na[k] == pytest.approx(nb[k], rel=1e-12, abs=1e-12), k
    # the saved file loads and runs
    ctl = tandem.load_controller(str(py_file))
    assert ctl.method == "clme"
