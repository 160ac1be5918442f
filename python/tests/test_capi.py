"""The C ABI from Python: the ctypes structs of examples/capi/osl_controller.py have the layout the C
compiler gives include/tandem/capi/tandem.h (tests/runtime/capi_layout.c prints it), and the fault
and mode names of the library are the module's."""
import ctypes
import os
import subprocess
import sys

import pytest

import tandem
from conftest import src


def c_layout():
    exe = os.environ.get("TANDEM_CAPI_LAYOUT")
    if not exe or not os.path.exists(exe):
        pytest.skip("TANDEM_CAPI_LAYOUT not given")
    out = subprocess.run([exe], capture_output=True, text=True, check=True, timeout=60).stdout
    fields, sizes = {}, {}
    for line in out.splitlines():
        w = line.split()
        if w[1] == "sizeof":
            sizes[w[0]] = int(w[2])
        else:
            fields[(w[0], w[1])] = (int(w[2]), int(w[3]))
    return fields, sizes


def example():
    sys.path.insert(0, src("examples/capi"))
    import osl_controller
    return osl_controller


def test_ctypes_structs_have_the_c_layout():
    fields, sizes = c_layout()
    ex = example()
    for name, cls in (("tandem_sample", ex.Sample), ("tandem_command", ex.Command)):
        assert ctypes.sizeof(cls) == sizes[name], name
        names = [f[0] for f in cls._fields_]
        assert names == [f for (s, f) in fields if s == name], name  # same fields, same order
        for f in names:
            d = getattr(cls, f)
            assert (d.offset, d.size) == fields[(name, f)], (name, f)


def test_library_names_faults_and_modes_as_the_module():
    lib_path = os.environ.get("TANDEM_CAPI_LIB")
    if not lib_path:
        pytest.skip("TANDEM_CAPI_LIB not given")
    lib = example().load(lib_path)
    for f in tandem.Fault:
        assert lib.tandem_fault_name(int(f)).decode() == f.name.lower()
    assert lib.tandem_fault_name(0) is None
    assert lib.tandem_fault_name(int(tandem.Fault.STALE_INPUT | tandem.Fault.ESTOP)) is None
    assert lib.tandem_fault_name(1 << tandem.FAULT_BIT_COUNT) is None
    for m in tandem.SupervisorMode:
        assert lib.tandem_mode_name(int(m)).decode() == m.name.lower()
    assert lib.tandem_mode_name(-1) is None and lib.tandem_mode_name(len(tandem.SupervisorMode)) is None
