"""File names (docs/parameter_files.md "Naming files"): tandem.resource_path resolves preset: and
data: names by the program's own C++ rule (io::resolve_input), so Python and `tandem` agree, and
keeps Python's fallback for plain relative paths (the working directory first, then the bundled
folder)."""
import os
from pathlib import Path

import pytest

import tandem
from conftest import SOURCE, src, run_cli


def same(a: str, b: str) -> bool:
    return os.path.samefile(a, b)


def test_a_preset_is_the_bundled_parameter_file():
    p = tandem.resource_path("preset:fsm/default_knee")
    assert same(p, src("params/fsm/default_knee.json"))
    # with its extension: the same file, as on the command line
    assert tandem.resource_path("preset:fsm/default_knee.json") == p
    assert tandem.load_controller("preset:fsm/default_knee").method == "fsm"


def test_a_data_name_is_the_bundled_data_file():
    assert same(tandem.resource_path("data:btk_plugingait/PiG_Motion3_FF.c3d"),
                src("data/btk_plugingait/PiG_Motion3_FF.c3d"))
    # not checked when resolved: the reader names the missing file
    missing = tandem.resource_path("data:btk_plugingait/none.c3d")
    assert Path(missing).parent.samefile(src("data/btk_plugingait")) and Path(missing).name == "none.c3d"
    with pytest.raises(tandem.DataError, match="none.c3d"):
        tandem.read_c3d(missing)


def test_an_unknown_preset_names_where_it_looked_and_the_presets():
    with pytest.raises(ValueError) as e:
        tandem.resource_path("preset:fsm/none")
    m = str(e.value)
    assert m.startswith("preset:fsm/none: no such bundled preset (looked for "), m
    assert str(Path("params") / "fsm" / "none.json") in m and "clme/vallery2009_level" in m
    with pytest.raises(ValueError, match="no such bundled preset"):
        tandem.load_controller("preset:fsm/none")


def test_names_that_climb_out_are_refused():
    # params/../params/fsm/default_knee.json exists, and is still refused
    with pytest.raises(ValueError, match="no such bundled preset"):
        tandem.resource_path("preset:../params/fsm/default_knee")
    with pytest.raises(ValueError, match="expected data:<folder>/<file>"):
        tandem.resource_path("data:../params/fsm/default_knee.json")


def test_plain_paths_the_working_directory_first_then_the_bundled_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # missing here: the bundled file
    assert same(tandem.resource_path("params/fsm/default_knee.json"), src("params/fsm/default_knee.json"))
    # present here: the local one, as given
    (tmp_path / "params" / "fsm").mkdir(parents=True)
    (tmp_path / "params" / "fsm" / "default_knee.json").write_text("{}")
    assert tandem.resource_path("params/fsm/default_knee.json") == "params/fsm/default_knee.json"
    # missing in both: unchanged, for the error that follows
    assert tandem.resource_path("nowhere/x.json") == "nowhere/x.json"
    assert tandem.resource_path(Path("nowhere/x.json")) == "nowhere/x.json"


def test_python_and_the_program_resolve_a_preset_to_the_same_file(tandem_cli):
    # the program run from its build folder uses the source tree, as the build tree's package does
    root = run_cli(tandem_cli, "--print-data-dir").stdout.strip()
    assert same(root, str(SOURCE))
    assert same(tandem.resource_path("preset:supervisor/lv2024_knee"),
                os.path.join(root, "params", "supervisor", "lv2024_knee.json"))
