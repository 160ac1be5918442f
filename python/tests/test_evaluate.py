"""tandem.evaluate is `tandem eval`: the same job (eval::run_eval_job) under both faces, so the same
scores and the same messages."""
import json

import pytest

import tandem
from conftest import run_cli

TRIALS = ["data:schreiber2019_subset/2014001_C4_05.c3d", "data:schreiber2019_subset/2014004_C4_02.c3d",
          "data:schreiber2019_subset/2014007_C4_04.c3d"]


def test_evaluate_gives_the_scores_of_tandem_eval(tandem_cli):
    args = ["eval", "--methods", "mean_curve,clme", "--json"]
    for t in TRIALS:
        args += ["--c3d", t]
    cli = json.loads(run_cli(tandem_cli, *args).stdout)
    e = tandem.evaluate(c3d=TRIALS, methods=["mean_curve", "clme"])
    py = e.json
    assert len(py["subjects"]) == 3 and py["strides"] > 0  # three held-out subjects, whole strides scored
    for key in ("subjects", "trial_sides", "strides", "inputs", "methods", "summary", "per_subject", "folds", "notes"):
        assert py[key] == cli[key], key
    assert e.methods == ["mean_curve", "clme"]
    assert e.subjects == cli["subjects"]
    # the tables agree with the JSON: the pooled CLME angle RMSE printed in the summary
    clme = [k for k, v in py["summary"].items() if v["method"] == "clme"]
    assert clme and e.summary[clme[0]]["pooled"]["rmse_deg"] == pytest.approx(py["summary"][clme[0]]["pooled"]["rmse_deg"])


def test_a_bad_method_raises_with_the_message_of_tandem_eval(tandem_cli):
    r = run_cli(tandem_cli, "eval", "--c3d", TRIALS[0], "--methods", "no_such_method", check=False)
    assert r.returncode == 2
    prefix = "tandem: usage error: "
    assert r.stderr.startswith(prefix)
    msg = r.stderr[len(prefix):].strip()
    assert 'unknown method "no_such_method"' in msg
    with pytest.raises(ValueError) as e:
        tandem.evaluate(c3d=TRIALS[:1], methods=["no_such_method"])
    assert str(e.value) == msg
