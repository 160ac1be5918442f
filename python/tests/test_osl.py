"""tandem.osl: the Open Source Leg conventions (joint-side rad, load cell Fz positive downward, gear
ratio, torque or impedance out), checked against the controller driven directly in tandem's
conventions, and run inside the real opensourceleg SoftRealtimeLoop on recorded gait (skipped when
the Open Source Leg's source is absent)."""
import os
import sys
import warnings

import numpy as np
import pytest

import tandem
import tandem.osl as osl
from conftest import src

FSM = src("params/fsm/default_knee.json")
TRIAL = src("data/btk_plugingait/PiG_Motion3_FF_angles.csv")  # 293 samples at 100 Hz, load from its events


def opensourceleg():
    d = os.environ.get("TANDEM_OSL_DIR", src("../shared/opensourceleg"))
    if not os.path.isdir(os.path.join(d, "opensourceleg")):
        pytest.skip(f"the Open Source Leg's source is not at {d}")
    if d not in sys.path:
        sys.path.insert(0, d)
    return pytest.importorskip("opensourceleg")


def recorded(n=300):
    ctl = tandem.load_controller(FSM)
    inp = tandem.replay_inputs(TRIAL, "left", hip_angle_def=ctl.hip_angle_def)
    n = min(n, len(inp.t))
    return {k: np.asarray(getattr(inp, k))[:n] for k in ("knee", "knee_velocity", "load")}


def adapter(**kw):
    with warnings.catch_warnings():  # (KneeController warns when the supervisor's gear ratio is not the OSL's)
        warnings.simplefilter("ignore")  # the bundled file's transmission is not the OSL's 41.5
        return osl.KneeController(FSM, **kw)


def test_adapter_is_the_supervised_controller_with_the_conversions():
    r = recorded()
    a = adapter()
    rate = a.controller.rate_hz
    got = [a.update(i / rate, r["knee"][i], r["knee_velocity"][i], -r["load"][i]) for i in range(len(r["knee"]))]
    ref = tandem.load_controller(FSM, supervisor=True)
    ref.enable()
    out = ref.step_many(np.arange(len(r["knee"])) / rate, knee_angle=r["knee"], knee_velocity=r["knee_velocity"],
                        load_fz=r["load"])
    np.testing.assert_array_equal([c.torque for c in got], out["torque"])
    np.testing.assert_array_equal([c.faults for c in got], out["faults"])
    np.testing.assert_array_equal([c.mode for c in got], out["supervisor_mode"])
    assert {int(p) for p in out["phase"]} == {0, 1, 2, 3}  # a whole gait cycle: the load sign is right
    assert got[-1].mode == tandem.SupervisorMode.ACTIVE


def test_the_wrong_load_sign_never_reaches_late_stance():
    r = recorded()
    right, wrong = adapter(), adapter(load_sign=1.0)  # wrong: as if the leg's Fz were compression positive
    rate = right.controller.rate_hz
    pr, pw = set(), set()
    for i in range(len(r["knee"])):
        pr.add(right.update(i / rate, r["knee"][i], r["knee_velocity"][i], -r["load"][i]).phase)
        pw.add(wrong.update(i / rate, r["knee"][i], r["knee_velocity"][i], -r["load"][i]).phase)
    assert pr == {0, 1, 2, 3}
    assert 1 not in pw  # late stance needs the stance load (183.9 N above the offset)


def test_impedance_command_gives_the_torque_at_the_sample():
    r = recorded()
    a = adapter()
    rate = a.controller.rate_hz
    active = 0
    for i in range(len(r["knee"])):
        th, dth = r["knee"][i], r["knee_velocity"][i]
        c = a.update(i / rate, th, dth, -r["load"][i])
        assert c.stiffness >= 0 and c.damping >= 0
        if c.stiffness > 0:
            assert c.stiffness * (c.theta_eq - th) - c.damping * dth == pytest.approx(c.torque, rel=1e-9, abs=1e-9)
        if c.mode == tandem.SupervisorMode.ACTIVE:
            active += 1
            k, b = a.controller.gains()
            assert (c.stiffness, c.damping) == (k, b)  # the phase's own impedance, unscaled once active
    assert active > 100


def test_soft_start_scales_the_impedance():
    a = adapter()
    c = a.update(0.0, 0.1, 0.0, -700.0)
    assert c.mode == tandem.SupervisorMode.SOFT_START
    k, b = a.controller.gains()
    s = a.controller.supervisor_scale
    assert 0 <= s < 1 and c.stiffness == pytest.approx(k * s) and c.damping == pytest.approx(b * s)


def test_knee_sign_and_offset():
    r = recorded(150)
    a, f = adapter(), adapter(knee_sign=-1.0, knee_offset=0.3)
    rate = a.controller.rate_hz
    for i in range(len(r["knee"])):
        c = a.update(i / rate, r["knee"][i], r["knee_velocity"][i], -r["load"][i])
        # the same knee seen by a leg that counts extension positive from 0.3 rad
        d = f.update(i / rate, 0.3 - r["knee"][i], -r["knee_velocity"][i], -r["load"][i])
        assert d.torque == pytest.approx(-c.torque, abs=1e-12)
        assert d.stiffness == c.stiffness and d.damping == c.damping
        if c.stiffness > 0:
            assert d.theta_eq == pytest.approx(0.3 - c.theta_eq, abs=1e-12)


def test_motor_side_readings_use_the_gear_ratio():
    class Knee:
        gear_ratio = osl.OSL_KNEE_GEAR_RATIO
        output_position, output_velocity = 0.4, -1.2
        motor_position, motor_velocity = 0.4 * osl.OSL_KNEE_GEAR_RATIO, -1.2 * osl.OSL_KNEE_GEAR_RATIO

    class Cell:
        fz = -650.0

    a, b = adapter(), adapter()
    c1 = a.read_leg(0.0, Knee(), Cell())
    c2 = b.read_leg(0.0, Knee(), Cell(), motor_side=True)
    assert c1.torque == pytest.approx(c2.torque, rel=1e-12, abs=1e-12)
    assert osl.OSL_KNEE_GEAR_RATIO == pytest.approx(41.5)


def test_gear_ratio_mismatch_warns_and_bad_conventions_raise():
    with pytest.warns(UserWarning, match="gear_ratio"):
        osl.KneeController(FSM)
    with pytest.raises(ValueError):
        adapter(load_sign=0.5)
    with pytest.raises(ValueError):
        adapter(gear_ratio=-1)
    with pytest.raises(ValueError, match="supervisor"):
        osl.KneeController(tandem.load_controller(FSM))


def test_impedance_from_by_hand():
    k, b, eq = osl.impedance_from(torque=10.0, theta=0.5, dtheta=2.0, stiffness=100.0, damping=3.0)
    assert (k, b) == (100.0, 3.0) and eq == pytest.approx(0.5 + (10 + 6) / 100)
    assert osl.impedance_from(5.0, 0.2, 1.0, 0.0, 2.0) == (0.0, 2.0, 0.2)


def test_inside_the_open_source_legs_soft_realtime_loop():
    opensourceleg()
    from opensourceleg.utilities import units
    sys.path.insert(0, src("examples/python"))
    import osl_replay

    knee, cmds, inp = osl_replay.run(FSM, TRIAL, seconds=2.5, output="impedance", loop_dt=0.002)
    assert len(cmds) == len(knee.sent) == 250  # 2.5 s at the file's 100 Hz, one command per tick
    assert all(s[0] == "impedance" and len(s) == 4 for s in knee.sent)
    for s, c in zip(knee.sent, cmds):
        assert s[1:] == (c.stiffness, c.damping, c.theta_eq)
    # once active, early stance sends the file's impedance and its equilibrium (5 deg, in rad through the
    # OSL's units) whenever the torque was not limited: the actuator's law is then the FSM's own
    eq_rad = units.convert_to_default(5.0, units.Position.deg)
    early = [c for c in cmds if c.mode == tandem.SupervisorMode.ACTIVE and c.phase == 0 and c.faults == 0]
    assert early, "no unlimited early-stance step in the first second"
    for c in early:
        assert c.stiffness == pytest.approx(99.372, rel=1e-6) and c.damping == pytest.approx(3.180, rel=1e-4)
        assert c.theta_eq == pytest.approx(eq_rad, abs=1e-9)
    knee2, cmds2, _ = osl_replay.run(FSM, TRIAL, seconds=0.5, output="torque", loop_dt=0.002)
    assert [s[1] for s in knee2.sent] == [c.torque for c in cmds2]
    assert cmds2 == cmds[:50]  # the same controller, the same samples: the same commands


@pytest.mark.parametrize("params", ["params/clme/vallery2009_level.json", "params/mlcm/lv2024_subject1.json",
                                    "params/fsm/default_knee.json", "params/phase/schreiber2019.json"])
def test_every_method_offers_impedance_and_apply_refuses_without_a_law(params):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = osl.KneeController(src(params))
    assert a.has_impedance
    c = a.update(0.0, 0.2, 0.0, -600.0)

    class Knee:
        def __init__(self):
            self.sent = []

        def set_output_torque(self, v):
            self.sent.append(("torque", v))

        def set_output_impedance(self, k, b):
            self.sent.append(("impedance", k, b))

        def set_output_position(self, v):
            self.sent.append(("position", v))

    k = Knee()
    a.apply(k, c, "impedance")
    assert k.sent == [("impedance", c.stiffness, c.damping), ("position", c.theta_eq)]
    a.has_impedance = False  # as for a controller whose gains() is None
    with pytest.raises(ValueError, match="no joint impedance law"):
        a.apply(k, c, "impedance")
    with pytest.raises(ValueError, match="output"):
        a.apply(k, c, "stiffness")
