"""Readers on the bundled files against values read independently (numpy on the text files), and
every kind of corrupted file gives tandem.DataError naming the file and the place."""
import math
import shutil

import numpy as np
import pytest

import tandem
from conftest import src

PIG_CSV = src("data/btk_plugingait/PiG_Motion3_FF_angles.csv")
PIG_MAP = src("data/btk_plugingait/angles_map.json")
PIG_C3D = src("data/btk_plugingait/PiG_Motion3_FF.c3d")
IK_MOT = src("data/schreiber2019_subset/2014001_C4_05_ik.mot")


def test_csv_with_a_map_is_the_file_in_rad():
    tr = tandem.read_trial(PIG_CSV, PIG_MAP)
    raw = np.loadtxt(PIG_CSV, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(tr.time, raw[:, 0])
    np.testing.assert_allclose(tr.get("knee", "right"), np.deg2rad(raw[:, 4]), rtol=1e-15, atol=0)
    np.testing.assert_allclose(tr.get("hip", "left"), np.deg2rad(raw[:, 1]), rtol=1e-15, atol=0)
    assert tr.units()["knee_angle_right"] == "rad" and tr.units()["time"] == "s"
    assert set(tr.columns()) == {"time", "hip_angle_left", "knee_angle_left", "hip_angle_right", "knee_angle_right"}
    # a dict map is the same map
    import json
    tr2 = tandem.read_trial(PIG_CSV, json.load(open(PIG_MAP)))
    np.testing.assert_array_equal(tr2.get("knee", "right"), tr.get("knee", "right"))


def test_opensim_mot_with_the_builtin_map():
    tr = tandem.read_trial(IK_MOT, "builtin:opensim_ik:-1")
    lines = open(IK_MOT).read().splitlines()
    head = lines.index("endheader") + 1
    names = lines[head].split("\t")
    data = np.array([[float(x) for x in ln.split()] for ln in lines[head + 1:] if ln.strip()])
    np.testing.assert_allclose(tr.time, data[:, 0], rtol=0, atol=1e-12)
    knee = data[:, names.index("knee_angle_r")]
    # OpenSim's knee_angle is extension positive in some models: the map's sign -1 gives flexion positive
    np.testing.assert_allclose(tr.get("knee", "right"), -np.deg2rad(knee), rtol=1e-12, atol=1e-15)


def test_c3d_plugin_gait_angles_and_events():
    tr = tandem.read_trial(PIG_C3D)
    assert tr.has("knee", "right") and tr.has("hip", "left")
    csv = tandem.read_trial(PIG_CSV, PIG_MAP)  # the same angles exported by BTK (4 decimals, deg)
    k = np.interp(csv.time, tr.time, tr.get("knee", "right"))
    assert np.max(np.abs(k - csv.get("knee", "right"))) < math.radians(0.001)
    strikes = tr.events_of("Foot Strike", "right")
    assert len(strikes) >= 1 and all(tr.time[0] <= e.time <= tr.time[-1] + 1 for e in strikes)


def test_csv_needs_a_map():
    with pytest.raises(ValueError, match="column map is needed"):
        tandem.read_trial(PIG_CSV)


@pytest.mark.parametrize("kind", ["missing", "directory", "text_cell", "short_row", "time_backwards", "empty"])
def test_corrupted_csv_is_a_data_error_naming_the_file(kind, tmp_path):
    p = tmp_path / f"{kind}.csv"
    lines = open(PIG_CSV).read().splitlines()
    if kind == "directory":
        p.mkdir()
    elif kind == "text_cell":
        lines[5] = lines[5].replace(lines[5].split(",")[2], "abc", 1)
    elif kind == "short_row":
        lines[7] = ",".join(lines[7].split(",")[:3])
    elif kind == "time_backwards":
        lines[9], lines[10] = lines[10], lines[9]
    elif kind == "empty":
        lines = []
    if kind not in ("missing", "directory"):
        p.write_text("\n".join(lines) + ("\n" if lines else ""))
    with pytest.raises(tandem.DataError) as e:
        tandem.read_trial(str(p), PIG_MAP)
    msg = str(e.value)
    assert str(p) in msg or p.name in msg, msg
    if kind in ("text_cell", "short_row"):  # file:line of the bad row
        assert f"{p.name}:{6 if kind == 'text_cell' else 8}:" in msg, msg


@pytest.mark.parametrize("cut", [10, 512, 4000, -100])
def test_truncated_c3d_is_a_data_error(cut, tmp_path):
    data = open(PIG_C3D, "rb").read()
    p = tmp_path / "cut.c3d"
    p.write_bytes(data[:cut] if cut > 0 else data[:cut])
    with pytest.raises(tandem.DataError) as e:
        tandem.read_trial(str(p))
    assert "cut.c3d" in str(e.value)


def test_c3d_with_a_broken_parameter_section_is_a_data_error(tmp_path):
    data = bytearray(open(PIG_C3D, "rb").read())
    data[0] = 250  # the parameter block pointer far beyond the file
    p = tmp_path / "bad.c3d"
    p.write_bytes(bytes(data))
    with pytest.raises(tandem.DataError, match="bad.c3d"):
        tandem.read_trial(str(p))


def test_mot_without_endheader_is_a_data_error(tmp_path):
    p = tmp_path / "noend.mot"
    p.write_text(open(IK_MOT).read().replace("endheader", "endhead"))
    with pytest.raises(tandem.DataError, match="noend.mot"):
        tandem.read_trial(str(p), "builtin:opensim_ik:-1")


def test_bad_map_is_an_error_naming_the_field(tmp_path):
    with pytest.raises(tandem.Error) as e:
        tandem.read_trial(PIG_CSV, {"time": {"column": "time_s", "unit": "s"},
                                    "columns": {"knee_flexion_r_deg": {"joint": "knee", "side": "right",
                                                                       "quantity": "angle", "unit": "furlong"}}})
    assert "unit" in str(e.value)
