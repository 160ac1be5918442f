"""A tandem controller inside the Open Source Leg's soft real-time loop, on recorded gait.

    PYTHONPATH=build/python:../shared/opensourceleg python3 examples/python/osl_replay.py \
        [params/fsm/default_knee.json [data/btk_plugingait/PiG_Motion3_FF_angles.csv [seconds]]]

The recorded trial stands in for the leg: each tick of opensourceleg's SoftRealtimeLoop takes the next
sample, presents it as the leg would (joint-side knee angle in rad, the load cell's Fz in N positive
downward), runs tandem.osl.KneeController on it and sends the command to a recording stand-in of the
knee actuator, in torque or impedance mode. On a leg, the stand-ins are osl.knee and osl.loadcell and
the loop body is the same three lines (read_leg, apply). docs/python.md, "Open Source Leg".
"""
import sys
from pathlib import Path

import tandem
import tandem.osl


class RecordedKnee:
    """The attributes of an opensourceleg actuator the adapter uses, fed from a recording."""

    def __init__(self, gear_ratio):
        self.gear_ratio = gear_ratio
        self.output_position = 0.0
        self.output_velocity = 0.0
        self.sent = []  # what the controller commanded: ("torque", tau) or ("impedance", k, b, theta_eq)

    @property
    def motor_position(self):
        return self.output_position * self.gear_ratio

    @property
    def motor_velocity(self):
        return self.output_velocity * self.gear_ratio

    def set_output_torque(self, value):
        self.sent.append(("torque", value))

    def set_output_impedance(self, k, b):
        self.sent.append(("impedance", k, b))

    def set_output_position(self, value):
        self.sent[-1] = self.sent[-1] + (value,)


class RecordedLoadcell:
    fz = 0.0


def run(params, trial, seconds=2.0, output="torque", loop_dt=None):
    """Replays `seconds` of `trial` through a KneeController at the parameter file's control rate,
    one sample per tick of opensourceleg.utilities.SoftRealtimeLoop. Returns (knee, commands,
    inputs): the stand-in actuator with everything sent, the KneeCommand of every tick, and the
    tandem-convention inputs that were replayed."""
    from opensourceleg.utilities import SoftRealtimeLoop

    knee_ctl = tandem.osl.KneeController(params)  # behind its supervisor, soft start at once
    inputs = tandem.replay_inputs(trial, "left", hip_angle_def=knee_ctl.controller.hip_angle_def)
    rate = knee_ctl.controller.rate_hz
    n = min(len(inputs.t), int(seconds * rate))
    knee, cell = RecordedKnee(tandem.osl.OSL_KNEE_GEAR_RATIO), RecordedLoadcell()
    commands = []
    clock = SoftRealtimeLoop(dt=loop_dt or 1.0 / rate, report=False)
    for i, _ in enumerate(clock):
        if i >= n:
            clock.stop()
            break
        # the leg's readings: joint side (rad), load cell Fz positive downward (compression -> negative)
        knee.output_position, knee.output_velocity = inputs.knee[i], inputs.knee_velocity[i]
        cell.fz = -inputs.load[i]
        cmd = knee_ctl.read_leg(i / rate, knee, cell, human_angle=[inputs.sound_hip[i], inputs.sound_knee[i]],
                                human_velocity=[inputs.sound_hip_velocity[i], inputs.sound_knee_velocity[i]],
                                thigh_angle=inputs.thigh[i])
        knee_ctl.apply(knee, cmd, output)
        commands.append(cmd)
    return knee, commands, inputs


if __name__ == "__main__":
    root = Path(__file__).resolve().parents[2]
    params = sys.argv[1] if len(sys.argv) > 1 else str(root / "params/fsm/default_knee.json")
    trial = sys.argv[2] if len(sys.argv) > 2 else str(root / "data/btk_plugingait/PiG_Motion3_FF_angles.csv")
    knee, commands, _ = run(params, trial, float(sys.argv[3]) if len(sys.argv) > 3 else 2.0)
    for i in range(0, len(commands), max(1, len(commands) // 10)):
        c = commands[i]
        print(f"tick {i:4d}  torque {c.torque:8.3f} N m  k {c.stiffness:7.2f} N m/rad  b {c.damping:5.2f}  "
              f"theta_eq {c.theta_eq:6.3f} rad  mode {tandem.SupervisorMode(c.mode).name}  faults {c.fault_names}")
