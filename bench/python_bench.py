"""Benchmarks of the Python module (not a test; docs/python.md, "Speed"):

    PYTHONPATH=build/python python3 bench/python_bench.py
    ./build/bench/tandem_bench --benchmark_filter='BM_Replay<double>'   # the C++ replay, same samples

1. one step() from Python (a supervised controller, preallocated nothing: the call as a user writes it),
   and for comparison one tandem_step() of the C ABI through ctypes (build/libtandem_capi.so, the
   structs of examples/capi/osl_controller.py allocated once);
2. step_many() throughput on the bundled Plug-in-Gait trial (PiG_Motion3_FF, 293 samples at 100 Hz,
   as bench/replay_bench.cpp), per call on the trial and on the trial repeated 100 times (29 300
   samples: the per-call cost of building the output arrays spread out), with reset() before each
   call as eval::replay_samples does. Best of 5 repetitions of CPU time (time.process_time, as Google
   Benchmark's CPU column: the machine is shared), samples per second."""
import sys
import time
from pathlib import Path

import numpy as np

import tandem

ROOT = Path(__file__).resolve().parents[1]
TRIAL = ROOT / "data/btk_plugingait/PiG_Motion3_FF_angles.csv"
PARAMS = {"clme": "params/clme/vallery2009_level.json", "mlcm": "params/mlcm/lv2024_subject1.json",
          "fsm": "params/fsm/default_knee.json"}


def best(fn, reps=5, min_time=0.2):
    """Seconds per call: best of `reps` runs of at least min_time each, the clock read once per batch
    (reading it costs more than a step)."""
    batch = 1
    while True:  # a batch long enough that the clock's cost does not count
        t0 = time.process_time()
        for _ in range(batch):
            fn()
        if time.process_time() - t0 > 0.01:
            break
        batch *= 4
    out = []
    for _ in range(reps):
        n, t0 = 0, time.process_time()
        while True:
            for _ in range(batch):
                fn()
            n += batch
            dt = time.process_time() - t0
            if dt >= min_time:
                break
        out.append(dt / n)
    return min(out)


def samples(ctl, repeat):
    inp = tandem.replay_inputs(str(TRIAL), "R", hip_angle_def=ctl.hip_angle_def)
    s = inp.samples(ctl.transmission_ratio)
    if repeat == 1:
        return s
    period = s["t"][-1] - s["t"][0] + (s["t"][1] - s["t"][0])
    out = {k: np.concatenate([v] * repeat) for k, v in s.items()}
    out["t"] = np.concatenate([s["t"] + r * period for r in range(repeat)])
    out["seq"] = np.arange(len(out["t"]), dtype=np.uint32)
    return out


def main():
    print(f"tandem {tandem.__version__}, Python {sys.version.split()[0]}, numpy {np.__version__}")
    ctl = tandem.load_controller(ROOT / PARAMS["fsm"], supervisor=True, rate_hz=100.0)
    ctl.enable()
    k = [0]

    def one():
        k[0] += 1
        ctl.step(k[0] * 0.01, knee_angle=0.3, knee_velocity=0.0, load_fz=700.0)

    print(f"step() from Python, supervised FSM: {best(one) * 1e9:.0f} ns per call")
    bare = tandem.load_controller(ROOT / PARAMS["fsm"])
    print(f"step() from Python, bare FSM:       "
          f"{best(lambda: bare.step(0.0, knee_angle=0.3, knee_velocity=0.0, load_fz=700.0)) * 1e9:.0f} ns per call")
    lib_path = ROOT / "build" / "libtandem_capi.so"
    if lib_path.exists():  # the same step through the C ABI and ctypes, structs allocated once
        import ctypes
        sys.path.insert(0, str(ROOT / "examples" / "capi"))
        import osl_controller as capi
        lib = capi.load(str(lib_path))
        h = lib.tandem_create_with_supervisor(str(ROOT / PARAMS["fsm"]).encode(), None, 100.0)
        lib.tandem_enable(h)
        smp, cmd = capi.Sample(), capi.Command()
        ps, pc = ctypes.byref(smp), ctypes.byref(cmd)
        j = [0]

        def c_step():
            j[0] += 1
            smp.t, smp.seq, smp.motor_angle, smp.load_fz = j[0] * 0.01, j[0], 0.3 * 50, 700.0
            lib.tandem_step(h, ps, pc)

        print(f"tandem_step() through ctypes, supervised FSM: {best(c_step) * 1e9:.0f} ns per call")
        lib.tandem_destroy(h)
    for name, p in PARAMS.items():
        c = tandem.load_controller(ROOT / p)
        for repeat in (1, 100):
            s = samples(c, repeat)
            n = len(s["t"])

            def run():
                c.reset()
                c.step_many(**s)

            dt = best(run)
            print(f"step_many {name:4s} {n:6d} samples: {n / dt / 1e6:6.2f} M samples/s ({dt * 1e9 / n:.1f} ns/sample)")


if __name__ == "__main__":
    main()
