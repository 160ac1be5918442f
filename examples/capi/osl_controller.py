"""Load the tandem C ABI (libtandem_capi.so) from Python with ctypes.

This mirrors what the Open Source Leg library's compiled-controller loader does (it wraps a shared
library with plain C structs in and out): define the structs, load the library, call create/step.
Not run in CI; documented in docs/runtime.md ("C ABI").

    python3 examples/capi/osl_controller.py build/libtandem_capi.so params/clme/vallery2009_level.json \
        [params/supervisor/vallery2009_knee.json]

On a real leg, fill the sample from the joint encoder, IMU and load cell in the leg's loop and send
`cmd.torque` (N m at the joint) to the actuator; keep the loop at the rate given to
tandem_create_with_supervisor (each step is one period of that rate for the supervisor's limits).
"""
import ctypes
import math
import sys

MAX_HUMAN_JOINTS = 6


class Sample(ctypes.Structure):
    _fields_ = [
        ("t", ctypes.c_double),
        ("seq", ctypes.c_uint32),
        ("estop", ctypes.c_uint32),
        ("human_angle", ctypes.c_double * MAX_HUMAN_JOINTS),
        ("human_velocity", ctypes.c_double * MAX_HUMAN_JOINTS),
        ("human_accel", ctypes.c_double * MAX_HUMAN_JOINTS),
        ("thigh_angle", ctypes.c_double),
        ("load_fz", ctypes.c_double),
        ("motor_angle", ctypes.c_double),
        ("motor_velocity", ctypes.c_double),
    ]


class Command(ctypes.Structure):
    _fields_ = [
        ("torque", ctypes.c_double),
        ("ref_angle", ctypes.c_double),
        ("ref_velocity", ctypes.c_double),
        ("raw_angle", ctypes.c_double),
        ("raw_velocity", ctypes.c_double),
        ("speed", ctypes.c_double),
        ("period", ctypes.c_double),
        ("lag", ctypes.c_double),
        ("faults", ctypes.c_uint32),
        ("phase", ctypes.c_int32),
        ("heel_strike", ctypes.c_int32),
        ("supervisor_mode", ctypes.c_int32),
    ]


def load(path):
    lib = ctypes.CDLL(path)
    lib.tandem_abi_version.restype = ctypes.c_int
    lib.tandem_create_with_supervisor.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_double]
    lib.tandem_create_with_supervisor.restype = ctypes.c_void_p
    lib.tandem_step.argtypes = [ctypes.c_void_p, ctypes.POINTER(Sample), ctypes.POINTER(Command)]
    lib.tandem_step.restype = ctypes.c_int
    for name in ("tandem_reset", "tandem_enable", "tandem_disable", "tandem_request_clear", "tandem_destroy"):
        getattr(lib, name).argtypes = [ctypes.c_void_p]
        getattr(lib, name).restype = None
    lib.tandem_last_error.restype = ctypes.c_char_p
    lib.tandem_fault_name.argtypes = [ctypes.c_uint32]  # names of one fault bit and of a mode (NULL -> None)
    lib.tandem_fault_name.restype = ctypes.c_char_p
    lib.tandem_mode_name.argtypes = [ctypes.c_int32]
    lib.tandem_mode_name.restype = ctypes.c_char_p
    if lib.tandem_abi_version() < 2:  # version 3 only added tandem_create_for_side
        raise RuntimeError("unsupported tandem ABI version %d" % lib.tandem_abi_version())
    return lib


class TandemController:
    """A knee controller behind the tandem safety supervisor."""

    def __init__(self, lib_path, param_path, rate_hz, supervisor_path=None):
        self.lib = load(lib_path)
        sup = supervisor_path.encode() if supervisor_path else None
        self.handle = self.lib.tandem_create_with_supervisor(param_path.encode(), sup, rate_hz)
        if not self.handle:
            raise RuntimeError(self.lib.tandem_last_error().decode())
        self.lib.tandem_enable(self.handle)

    def step(self, sample):
        cmd = Command()
        if self.lib.tandem_step(self.handle, ctypes.byref(sample), ctypes.byref(cmd)) != 0:
            raise RuntimeError(self.lib.tandem_last_error().decode())
        return cmd

    def close(self):
        if self.handle:
            self.lib.tandem_destroy(self.handle)
            self.handle = None


if __name__ == "__main__":
    ctl = TandemController(sys.argv[1], sys.argv[2], 1000.0, sys.argv[3] if len(sys.argv) > 3 else None)
    try:
        for k in range(2000):
            t = 0.001 * k
            s = Sample(t=t, seq=k)
            s.human_angle[0] = 0.35 * math.sin(2 * math.pi * t)
            s.human_angle[1] = 0.5 + 0.45 * math.sin(2 * math.pi * t - 1.0)
            s.human_velocity[0] = 0.35 * 2 * math.pi * math.cos(2 * math.pi * t)
            s.human_velocity[1] = 0.45 * 2 * math.pi * math.cos(2 * math.pi * t - 1.0)
            s.motor_angle = 91.0 * 0.5
            cmd = ctl.step(s)
            if k % 250 == 0:
                print("t %.3f s  torque %8.3f N m  ref %7.2f deg  faults 0x%x  mode %d"
                      % (t, cmd.torque, math.degrees(cmd.ref_angle), cmd.faults, cmd.supervisor_mode))
    finally:
        ctl.close()
