"""tandem.simulate is `tandem sim`: the same job (runtime::run_sim_job) under both faces, so the same
metrics, the same time series and the same messages."""
import json
import os
from pathlib import Path

import pytest

import tandem
from conftest import run_cli, src

CASES = [
    # controller, scenario, faults
    ("fsm", "steady", []),
    ("mlcm", "steady", ["missed_heel_strike@8.5-9.6"]),
]


@pytest.mark.parametrize("controller,scenario,faults", CASES)
def test_simulate_gives_the_metrics_of_tandem_sim(controller, scenario, faults, tandem_cli, tmp_path):
    cli_dir, py_dir = tmp_path / "cli", tmp_path / "py"
    args = ["sim", "--controller", controller, "--scenario", scenario, "--out", str(cli_dir), "--json", "--no-progress"]
    for f in faults:
        args += ["--fault", f]
    cli = json.loads(run_cli(tandem_cli, *args).stdout)
    py = tandem.simulate(controller=controller, scenario=scenario, faults=faults, out=py_dir)

    assert py["run_dir"] == str(py_dir)
    assert py["metrics"]["heel_strikes_expected"] > 5  # a real walk, not an empty run
    for key in ("controller", "params", "scenario", "rate_hz", "transmission_ratio", "metrics", "faults",
                "fault_summary", "fault_bits"):
        assert py[key] == cli[key], key
    assert len(py["faults"]) == len(faults)
    # the same samples written: the run directories differ only in the recorded command
    assert (py_dir / "timeseries.csv").read_bytes() == (cli_dir / "timeseries.csv").read_bytes()
    rec = tandem.read_run(str(py_dir))
    assert rec.command.startswith("tandem.simulate(")
    for k, v in py["metrics"].items():
        if v is not None:
            assert rec.metrics[k] == pytest.approx(v, rel=1e-9, abs=1e-12), k


def test_simulate_without_out_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = tandem.simulate(controller="fsm", params="preset:fsm/default_knee", scenario="steady")
    assert r["run_dir"] is None
    assert r["metrics"]["finite"] == 1
    assert list(tmp_path.iterdir()) == []


def test_a_bad_scenario_raises_with_the_message_of_tandem_sim(tandem_cli, tmp_path):
    r = run_cli(tandem_cli, "sim", "--controller", "fsm", "--scenario", "no_such_walk", "--out", str(tmp_path / "c"),
                check=False)
    assert r.returncode == 2  # a usage error
    prefix = "tandem: usage error: "
    assert r.stderr.startswith(prefix)
    cli_msg = r.stderr[len(prefix):].strip()
    assert "unknown scenario 'no_such_walk'" in cli_msg
    with pytest.raises(ValueError) as e:
        tandem.simulate(controller="fsm", scenario="no_such_walk", out=tmp_path / "p")
    assert str(e.value) == cli_msg
    assert not (tmp_path / "p").exists() and not (tmp_path / "c").exists()


def test_simulate_refuses_an_existing_run_directory_unless_force(tmp_path):
    out = tmp_path / "run"
    tandem.simulate(controller="fsm", out=out)
    with pytest.raises(tandem.DataError, match="exists"):
        tandem.simulate(controller="fsm", out=out)
    again = tandem.simulate(controller="fsm", out=out, force=True)
    assert again["run_dir"] == str(out)


def test_simulate_checks_its_options_as_the_program_does(tmp_path):
    with pytest.raises(ValueError, match="--level must be 1 or 2"):
        tandem.simulate(controller="fsm", level=3, out=tmp_path / "a")
    with pytest.raises(ValueError, match="--fault"):
        tandem.simulate(controller="fsm", faults=["no_such_fault@1-2"], out=tmp_path / "b")
    with pytest.raises(ValueError, match="--prosthetic-side"):
        tandem.simulate(controller="fsm", prosthetic_side="middle", out=tmp_path / "c")
    with pytest.raises(ValueError, match="give --controller or --params"):
        tandem.simulate(out=tmp_path / "d")
