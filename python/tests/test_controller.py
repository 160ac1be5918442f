"""Controllers from Python against the C++ replay: the same step() over the same samples gives the
same numbers, bit for bit (in-process eval::replay and the C ABI), and to the 9 digits of the
timeseries.csv written by the tandem program."""
import ctypes
import math
import os

import numpy as np
import pytest

import tandem
from conftest import run_cli, src

CASES = [  # (parameter file, trial, prosthetic side): the bundled cases of docs/replay.md
    ("params/clme/vallery2009_level.json", "data/btk_plugingait/PiG_Motion3_FF_angles.csv", "left"),
    ("params/mlcm/lv2024_subject1.json", "data/btk_plugingait/PiG_Motion3_FF.c3d", "left"),
    ("params/fsm/default_knee.json", "data/schreiber2019_subset/2014001_C4_05_ik.mot", "left"),
    ("params/phase/schreiber2019.json", "data/btk_plugingait/PiG_Motion3_FF.c3d", "left"),
]
IDS = ["clme", "mlcm", "fsm", "phase"]


def samples_for(params, trial, side):
    ctl = tandem.load_controller(src(params))
    rec = tandem.replay(src(params), src(trial), side)
    inputs = tandem.replay_inputs(src(trial), side, hip_angle_def=ctl.hip_angle_def)
    return ctl, rec, inputs.samples(ctl.transmission_ratio)


@pytest.mark.parametrize("params,trial,side", CASES, ids=IDS)
def test_step_many_is_the_cpp_replay_bit_for_bit(params, trial, side):
    ctl, rec, s = samples_for(params, trial, side)
    out = ctl.step_many(**s)
    assert len(out["torque"]) == len(rec.column("t_s")) > 50
    # the replay's columns are the controller's outputs (N m as is; angles in deg)
    np.testing.assert_array_equal(out["torque"], rec.column("torque_nm"))
    np.testing.assert_allclose(np.rad2deg(out["ref_angle"]), rec.column("ref_angle_deg"), rtol=0, atol=1e-12)
    assert np.all(np.isfinite(out["torque"])) and np.any(out["torque"] != 0)


@pytest.mark.parametrize("params,trial,side", CASES, ids=IDS)
def test_step_one_sample_at_a_time_equals_step_many(params, trial, side):
    ctl, _, s = samples_for(params, trial, side)
    n = len(s["t"])
    ref = ctl.step_many(**{k: v[:n] for k, v in s.items()})
    ctl.reset()
    for i in range(n):
        c = ctl.step(float(s["t"][i]), seq=int(s["seq"][i]), human_angle=s["human_angle"][i],
                     human_velocity=s["human_velocity"][i], human_accel=s["human_accel"][i],
                     thigh_angle=float(s["thigh_angle"][i]), load_fz=float(s["load_fz"][i]),
                     motor_angle=float(s["motor_angle"][i]), motor_velocity=float(s["motor_velocity"][i]))
        assert c.torque == ref["torque"][i] and c.ref_angle == ref["ref_angle"][i] and c.faults == ref["faults"][i], i
        assert c.phase == ref["phase"][i] and c.heel_strike == ref["heel_strike"][i]


def test_knee_side_inputs_are_motor_side_divided_by_the_transmission_ratio():
    ctl, _, s = samples_for(*CASES[2])
    a = ctl.step_many(**s)
    ctl.reset()
    r = ctl.transmission_ratio
    assert r > 1
    b = ctl.step_many(t=s["t"], seq=s["seq"], human_angle=s["human_angle"], human_velocity=s["human_velocity"],
                      human_accel=s["human_accel"], thigh_angle=s["thigh_angle"], load_fz=s["load_fz"],
                      knee_angle=s["motor_angle"] / r, knee_velocity=s["motor_velocity"] / r)
    # (x / r) * r is x or one ulp off: the torques agree to rounding, not necessarily bit for bit
    np.testing.assert_allclose(b["torque"], a["torque"], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("params,trial,side", CASES, ids=IDS)
def test_the_tandem_program_writes_the_same_torque(params, trial, side, tandem_cli, tmp_path):
    ctl, _, s = samples_for(params, trial, side)
    out = ctl.step_many(**s)
    run_cli(tandem_cli, "replay", "--params", src(params), "--trial", src(trial), "--prosthetic-side", side,
            "--out", str(tmp_path / "run"))
    csv = tandem.read_run(str(tmp_path / "run"))
    np.testing.assert_allclose(csv.column("torque_nm"), out["torque"], rtol=1e-8, atol=1e-9)  # %.9g in the file


def test_supervised_controller_matches_the_c_abi_bit_for_bit():
    lib_path = os.environ.get("TANDEM_CAPI_LIB")
    if not lib_path:
        pytest.skip("TANDEM_CAPI_LIB not given")
    import sys
    sys.path.insert(0, src("examples/capi"))
    import osl_controller as capi  # the ctypes structs of the example (layout checked in test_capi.py)
    params, sup = src("params/clme/vallery2009_level.json"), src("params/supervisor/vallery2009_knee.json")
    _, _, s = samples_for(*CASES[0])
    s = {k: np.concatenate([v] * 5) for k, v in s.items()}  # past the 1 s soft start
    n = len(s["t"])
    s["t"] = np.arange(n) / 1000.0  # one sample per period of the 1 kHz loop (the trial is at 100 Hz)
    s["seq"] = np.arange(n, dtype=np.uint32)
    py_ctl = tandem.load_controller(params, supervisor=sup, rate_hz=1000.0)
    py_ctl.enable()
    out = py_ctl.step_many(**{k: v[:n] for k, v in s.items()})
    lib = capi.load(lib_path)
    c = lib.tandem_create_with_supervisor(params.encode(), sup.encode(), 1000.0)
    assert c, lib.tandem_last_error()
    lib.tandem_enable(c)
    smp, cmd = capi.Sample(), capi.Command()
    try:
        for i in range(n):
            smp.t, smp.seq = float(s["t"][i]), int(s["seq"][i])
            for j in range(6):
                smp.human_angle[j] = s["human_angle"][i, j]
                smp.human_velocity[j] = s["human_velocity"][i, j]
                smp.human_accel[j] = s["human_accel"][i, j]
            smp.thigh_angle, smp.load_fz = s["thigh_angle"][i], s["load_fz"][i]
            smp.motor_angle, smp.motor_velocity = s["motor_angle"][i], s["motor_velocity"][i]
            assert lib.tandem_step(c, ctypes.byref(smp), ctypes.byref(cmd)) == 0
            assert cmd.torque == out["torque"][i] and cmd.faults == out["faults"][i], i
            assert cmd.supervisor_mode == out["supervisor_mode"][i], i
    finally:
        lib.tandem_destroy(c)
    assert out["supervisor_mode"][-1] == tandem.SupervisorMode.ACTIVE
    assert np.max(np.abs(out["torque"])) > 0.1


def test_fault_flags_and_names():
    assert tandem.Fault.STALE_INPUT == 1 << 3
    assert tandem.Fault.names(0) == []
    mask = int(tandem.Fault.STALE_INPUT | tandem.Fault.NOT_READY)
    assert tandem.Fault.names(mask) == ["stale_input", "not_ready"]
    assert [f.name.lower() for f in tandem.Fault] == [n for n, _ in tandem.fault_bits()]
    assert tandem.Fault.names(1 << 31) == ["unknown_bit_31"]
    with pytest.raises(ValueError):
        tandem.Fault.names(-1)
    assert [m.name.lower() for m in tandem.SupervisorMode] == ["disabled", "soft_start", "active", "fade_out",
                                                               "faulted", "estop"]


def test_bad_samples_give_fault_bits_and_zero_torque_not_an_exception():
    ctl = tandem.load_controller(src("params/fsm/default_knee.json"), supervisor=True)
    ctl.enable()
    for k in range(50):
        ctl.step(k * 1e-3, knee_angle=0.1, knee_velocity=0.0, load_fz=600.0)
    c = ctl.step(0.05, knee_angle=math.nan, knee_velocity=0.0, load_fz=600.0)
    assert c.faults & tandem.Fault.NON_FINITE_INPUT
    assert math.isfinite(c.torque)
    assert "non_finite_input" in tandem.Fault.names(c.faults)


def test_errors_carry_the_cpp_messages(tmp_path, tandem_cli):
    missing = str(tmp_path / "nope.json")
    with pytest.raises(tandem.Error) as e:
        tandem.load_controller(missing)
    assert missing in str(e.value)
    bad = tmp_path / "bad.json"
    text = open(src("params/fsm/default_knee.json")).read()
    bad.write_text(text.replace('"control_rate"', '"control_rate_x"', 1) if '"control_rate"' in text else "{")
    with pytest.raises(tandem.ParamError) as e:
        tandem.load_controller(str(bad))
    msg = str(e.value)
    assert str(bad) in msg
    r = run_cli(tandem_cli, "replay", "--params", str(bad), "--trial", src(CASES[2][1]), "--out",
                str(tmp_path / "r"), check=False)
    assert r.returncode == 1
    assert msg in r.stderr  # the program prints the same message
    ctl = tandem.load_controller(src("params/fsm/default_knee.json"))
    with pytest.raises(ValueError, match="motor_angle"):
        ctl.step_many(np.zeros(3), motor_angle=np.zeros(4))
    with pytest.raises(ValueError, match="not both"):
        ctl.step(0.0, motor_angle=0.0, knee_angle=0.0)


def test_step_takes_its_arguments_as_a_python_function_would():
    ctl = tandem.load_controller(src("params/fsm/default_knee.json"))
    # t by position or by name; every other field by name only; the defaults of the signature
    a = ctl.step(0.0, knee_angle=0.2, knee_velocity=0.0, load_fz=600.0)
    ctl.reset()
    b = ctl.step(t=0.0, knee_velocity=0.0, load_fz=600.0, knee_angle=0.2)
    assert (a.torque, a.ref_angle, a.faults) == (b.torque, b.ref_angle, b.faults)
    import inspect
    sig = inspect.signature(ctl.step)
    assert list(sig.parameters)[0] == "t" and sig.parameters["estop"].default is False
    assert sig.parameters["load_fz"].kind is inspect.Parameter.KEYWORD_ONLY
    for call, match in [(lambda: ctl.step(), "missing required argument 't'"),
                        (lambda: ctl.step(0.0, 1.0), "1 positional argument"),
                        (lambda: ctl.step(0.0, loadfz=1.0), "unexpected keyword argument 'loadfz'"),
                        (lambda: ctl.step(0.0, t=1.0), "multiple values for argument 't'"),
                        (lambda: ctl.step("now"), "t: expected a number"),
                        (lambda: ctl.step(0.0, load_fz="heavy"), "load_fz: expected a number")]:
        with pytest.raises(TypeError, match=match):
            call()
    with pytest.raises(ValueError, match="at most 6 joints"):
        ctl.step(0.0, human_angle=[0.0] * 7)
    assert ctl.step(0.1, knee_angle=0.2, estop=1).faults & tandem.Fault.ESTOP  # any truth value


def test_step_many_takes_its_arguments_as_a_python_function_would():
    ctl = tandem.load_controller(src("params/fsm/default_knee.json"))
    t = np.arange(3) * 0.01
    a = ctl.step_many(t, knee_angle=0.2, load_fz=600.0)
    ctl.reset()
    b = ctl.step_many(t=t, load_fz=600.0, knee_angle=0.2)
    np.testing.assert_array_equal(a["torque"], b["torque"])
    import inspect
    sig = inspect.signature(ctl.step_many)
    assert list(sig.parameters)[0] == "t" and sig.parameters["estop"].default is None
    assert sig.parameters["load_fz"].kind is inspect.Parameter.KEYWORD_ONLY
    for call, match in [(lambda: ctl.step_many(), "missing required argument 't'"),
                        (lambda: ctl.step_many(t, t), "1 positional argument"),
                        (lambda: ctl.step_many(t, loadfz=t), "unexpected keyword argument 'loadfz'"),
                        (lambda: ctl.step_many(t, t=t), "multiple values for argument 't'"),
                        (lambda: ctl.step_many("now"), "t: expected numbers")]:
        with pytest.raises(TypeError, match=match):
            call()
    for call, match in [(lambda: ctl.step_many(np.zeros((3, 2))), "t: expected a 1-D array"),
                        (lambda: ctl.step_many(t, load_fz="heavy"), "load_fz: expected numbers"),
                        (lambda: ctl.step_many(t, knee_angle=np.zeros(4)), "knee_angle: expected 3 values"),
                        (lambda: ctl.step_many(t, human_angle=np.zeros((3, 7))), "human_angle: expected shape"),
                        (lambda: ctl.step_many(t, seq=[0, 1]), "seq: expected 3 sequence numbers"),
                        (lambda: ctl.step_many(t, estop=[True]), "estop: expected 3 values")]:
        with pytest.raises(ValueError, match=match):
            call()


def test_step_many_reads_every_array_layout_alike():
    # float64 C-contiguous arrays are read in place, anything else converted first: strided views,
    # Fortran order, big-endian, read-only, lists, other integer types give the same numbers
    ctl, _, s = samples_for(*CASES[0])
    ref = ctl.step_many(**s)
    ctl.reset()
    n = len(s["t"])
    doubled = np.repeat(s["load_fz"], 2)
    ro = s["motor_angle"].copy()
    ro.flags.writeable = False
    other = {"t": list(s["t"]), "seq": s["seq"].astype(np.int64), "human_angle": np.asfortranarray(s["human_angle"]),
             "human_velocity": s["human_velocity"].astype(">f8"), "human_accel": s["human_accel"],
             "thigh_angle": s["thigh_angle"].astype(">f8"), "load_fz": doubled[::2], "motor_angle": ro,
             "motor_velocity": s["motor_velocity"]}
    assert not other["load_fz"].flags.c_contiguous and not other["human_angle"].flags.c_contiguous
    out = ctl.step_many(**other)
    assert list(out) == list(ref)
    for k in ref:
        np.testing.assert_array_equal(out[k], ref[k], err_msg=k)
    # the documented columns and types, each its own n values (writing one leaves the others)
    want = {"torque": np.float64, "ref_angle": np.float64, "ref_velocity": np.float64, "raw_angle": np.float64,
            "raw_velocity": np.float64, "speed": np.float64, "period": np.float64, "lag": np.float64,
            "gait_phase": np.float64, "faults": np.uint32, "phase": np.int32, "heel_strike": np.bool_}
    assert {k: v.dtype for k, v in out.items()} == {k: np.dtype(v) for k, v in want.items()}
    assert all(v.shape == (n,) for v in out.values())
    before = {k: v.copy() for k, v in out.items()}
    out["torque"][:] = 1e9
    out["gait_phase"][:] = 7.0
    for k in want:
        if k not in ("torque", "gait_phase"):
            np.testing.assert_array_equal(out[k], before[k], err_msg=k)
    sup = tandem.load_controller(src(CASES[2][0]), supervisor=True)
    m = sup.step_many(np.arange(4) * 0.01, knee_angle=0.1, load_fz=600.0)
    assert m["supervisor_mode"].dtype == np.uint8 and m["active"].dtype == np.uint8
    assert list(m)[-2:] == ["supervisor_mode", "active"]
    assert np.all(m["supervisor_mode"] == tandem.SupervisorMode.DISABLED)


def test_gains_are_the_impedance_of_the_current_phase():
    # params/fsm/default_knee.json holds the Open Source Leg example's impedances converted to N m/deg:
    # early stance k = 99.372 N m/rad, b = 3.180 N m s/rad, swing flexion k = 39.749, b = 0.063
    ctl = tandem.load_controller(src("params/fsm/default_knee.json"), rate_hz=100.0)
    assert ctl.gains() is not None
    c = ctl.step(0.0, knee_angle=0.05, load_fz=700.0)
    assert c.phase == 0
    k, b = ctl.gains()
    assert k == pytest.approx(99.372, rel=1e-6) and b == pytest.approx(3.180, rel=1e-4)
    # the torque is that law (before the limit): k (5 deg - theta) - b dtheta
    assert c.torque == pytest.approx(k * (math.radians(5) - 0.05), rel=1e-9)
