"""tandem.fit_phase is `tandem fit phase`: the same job (eval::run_phase_fit_job) under both faces, so
the same fit, the same JSON, the same written file and the same messages."""
import json

import pytest

import tandem
from conftest import run_cli

TRIALS = ["data:schreiber2019_subset/2014001_C4_05.c3d", "data:schreiber2019_subset/2014004_C4_02.c3d"]


def cli_args(*extra: str) -> list:
    args = ["fit", "phase", *extra]
    for t in TRIALS:
        args += ["--c3d", t]
    return args


def test_fit_phase_gives_the_json_and_the_file_of_tandem_fit_phase(tandem_cli, tmp_path):
    cli_file, py_file = tmp_path / "cli.json", tmp_path / "py.json"
    cli = json.loads(run_cli(tandem_cli, *cli_args("--cv", "--json", "--output", str(cli_file), "--name", "t")).stdout)
    py = tandem.fit_phase(c3d=TRIALS, cv=True, output=py_file, name="t")
    # two subjects, each trial once per leg: 4 trial sides, two folds, one per subject
    assert py["fit"]["trials"] == 4 and py["fit"]["strides"] > 0
    assert [f["held_out"] for f in py["cross_validation"]["folds"]] == ["2014001", "2014004"]
    assert cli["output"] == str(cli_file) and py["output"] == str(py_file)
    for d in (cli, py):
        del d["seconds"], d["output"]
    assert py == cli  # every figure, note and source string equal (the same job, the same doubles)
    assert py_file.read_bytes() == cli_file.read_bytes()
    assert tandem.load_controller(str(py_file)).method == "phase"
    # an existing output is refused, as the program refuses it
    with pytest.raises(tandem.DataError, match="exists"):
        tandem.fit_phase(c3d=TRIALS, output=py_file)


def test_the_options_reach_the_job(tandem_cli):
    # a right-only fit without toe offs, leave-one-file-out with three harmonics: the program's figures
    opts = ["--prosthetic-side", "right", "--no-toe-off", "--harmonics", "3", "--cv", "--cv-by", "file", "--json"]
    cli = json.loads(run_cli(tandem_cli, *cli_args(*opts)).stdout)
    py = tandem.fit_phase(c3d=TRIALS, prosthetic_side="right", no_toe_off=True, harmonics=3, cv=True, cv_by="file")
    assert py["fit"]["trials"] == 2 and py["load_cell"] == "load cell heel strikes"
    assert py["cross_validation"]["scheme"].startswith("leave-one-file-out")
    for d in (cli, py):
        del d["seconds"]
    assert py == cli


def usage_message(r) -> str:
    prefix = "tandem: usage error: "
    assert r.returncode == 2 and r.stderr.startswith(prefix), r.stderr
    return r.stderr[len(prefix):].strip()


def test_a_bad_template_raises_with_the_message_of_tandem_fit_phase(tandem_cli):
    # an unknown preset: a usage error (exit 2), ValueError in Python
    msg = usage_message(run_cli(tandem_cli, *cli_args("--template", "preset:phase/no_such_fit"), check=False))
    assert "preset:phase/no_such_fit: no such bundled preset" in msg
    with pytest.raises(ValueError) as e:
        tandem.fit_phase(c3d=TRIALS, template="preset:phase/no_such_fit")
    assert str(e.value) == msg
    # a parameter file of another method: a file error (exit 1), ParamError in Python
    r = run_cli(tandem_cli, *cli_args("--template", "preset:clme/vallery2009_level"), check=False)
    prefix = "tandem: error: "
    assert r.returncode == 1 and r.stderr.startswith(prefix), r.stderr
    msg = r.stderr[len(prefix):].strip()
    assert 'field method: expected "phase", got "clme"' in msg
    with pytest.raises(tandem.ParamError) as e:
        tandem.fit_phase(c3d=TRIALS, template="preset:clme/vallery2009_level")
    assert str(e.value) == msg


def test_option_errors_are_the_programs(tandem_cli):
    msg = usage_message(run_cli(tandem_cli, "fit", "phase", check=False))
    with pytest.raises(ValueError) as e:
        tandem.fit_phase()
    assert str(e.value) == msg == "fit phase: give --c3d or --trial files"
    # checked by the program's parser, by the job for Python
    with pytest.raises(ValueError, match="--cv-by: expected subject or file"):
        tandem.fit_phase(c3d=TRIALS, cv_by="trial")
    with pytest.raises(ValueError, match="--harmonics: expected 1..8, got 0"):
        tandem.fit_phase(c3d=TRIALS, harmonics=0)
