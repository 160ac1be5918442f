"""prosthetic_side in Python as on the command line (docs/glossary.md, "Prosthetic side"): the same
spellings, default right, the replayed knee is that leg's, a parameter file recorded for the other leg
is refused, fit_clme's file records the side it was fitted for."""
import json

import numpy as np
import pytest

import tandem
from conftest import run_cli, src

TRIAL = src("data/btk_plugingait/PiG_Motion3_FF_angles.csv")
FSM = src("params/fsm/default_knee.json")
CLME = src("params/clme/vallery2009_level.json")


def first_knee(side):
    t = np.genfromtxt(TRIAL, delimiter=",", names=True)
    return t[f"knee_flexion_{side}_deg"][0]


@pytest.mark.parametrize("spelling,side", [("left", "l"), ("LEFT", "l"), ("L", "l"), ("l", "l"),
                                           ("right", "r"), ("Right", "r"), ("R", "r"), ("r", "r")])
def test_replay_takes_every_spelling_and_replays_that_knee(spelling, side):
    run = tandem.replay(FSM, TRIAL, prosthetic_side=spelling)
    assert run.metrics["prosthetic_side_left"] == (1.0 if side == "l" else 0.0)
    assert run.columns["knee_measured_deg"][0] == pytest.approx(first_knee(side), abs=1e-9)
    inp = tandem.replay_inputs(TRIAL, spelling)
    assert np.rad2deg(inp.knee[0]) == pytest.approx(first_knee(side), abs=1e-9)


def test_the_default_is_right():
    assert abs(first_knee("l") - first_knee("r")) > 1.0  # the check can fail
    run = tandem.replay(FSM, TRIAL)
    assert run.metrics["prosthetic_side_left"] == 0.0
    assert run.columns["knee_measured_deg"][0] == pytest.approx(first_knee("r"), abs=1e-9)


@pytest.mark.parametrize("bad", ["both", "x", "", "sound", "lef"])
def test_other_spellings_are_refused_naming_the_accepted_ones(bad):
    with pytest.raises(ValueError, match="left or right"):
        tandem.replay_inputs(TRIAL, prosthetic_side=bad)


def test_a_file_for_the_other_leg_is_refused_one_without_the_field_works_for_both(tmp_path):
    j = json.loads(open(CLME).read())
    j["prosthetic_side"] = "left"
    left = tmp_path / "left.json"
    left.write_text(json.dumps(j))
    with pytest.raises(tandem.ParamError, match="the file is for the left prosthetic side, not the right one"):
        tandem.replay(str(left), TRIAL, "right")
    assert tandem.replay(str(left), TRIAL, "left").metrics["prosthetic_side_left"] == 1.0
    for s in ("left", "right"):
        assert len(tandem.replay(CLME, TRIAL, s).columns["t_s"]) > 50


def test_fit_clme_records_the_side_in_its_file(tmp_path):
    manifest = src("data/schreiber2019_subset/manifest.json")
    for side, want in (("L", "left"), ("right", "right"), ("both", "any")):
        fit = tandem.fit_clme(manifest, prosthetic_side=side, cross_validate=False)
        p = tmp_path / f"{want}.json"
        fit.save(str(p))
        assert json.loads(p.read_text())["prosthetic_side"] == want
