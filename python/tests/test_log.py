"""Run logs: a log written by `tandem run` read as numpy arrays, exported by `tandem log export` and by
tandem.export_log as CSV and .sto, read back equal to the records bit for bit; corrupted logs are
DataErrors; outputs are never replaced without --force."""
import numpy as np
import pytest

import tandem
from conftest import run_cli, src

PARAMS = src("params/clme/vallery2009_level.json")


@pytest.fixture(scope="module")
def log_path(tmp_path_factory, tandem_cli):
    p = tmp_path_factory.mktemp("log") / "run.tlog"
    run_cli(tandem_cli, "run", "--params", PARAMS, "--backend", "sim", "--duration", "2", "--virtual-clock",
            "--no-rt", "--log", str(p))
    return str(p)


def test_read_log_gives_the_records(log_path):
    log = tandem.read_log(log_path)
    assert log.records.dtype == tandem.log_record_dtype() and log.records.dtype.itemsize == 312
    assert log.header["record_count"] == len(log.records)
    assert log.header["controller"] and log.header["rate_hz"] > 0
    n = len(log.ticks)
    assert n == round(2 * log.header["rate_hz"])  # 2 s at the rate, every tick logged
    assert np.all(np.diff(log.ticks["t"]) > 0) and np.all(np.diff(log.ticks["seq"].astype(np.int64)) == 1)
    assert np.all(np.isfinite(log.ticks["torque"])) and np.any(log.ticks["torque"] != 0)
    assert set(log.ticks["supervisor_mode"]) <= {int(m) for m in tandem.SupervisorMode}


def read_csv(path):
    with open(path) as f:
        names = f.readline().strip().split(",")
    return names, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def check_table(names, data, ticks):
    assert names == tandem.log_tick_columns()
    assert data.shape == (len(ticks), len(names))
    col = {n: data[:, i] for i, n in enumerate(names)}
    np.testing.assert_array_equal(col["t_s"], ticks["t"])  # %.17g: doubles read back exactly
    np.testing.assert_array_equal(col["torque_nm"], ticks["torque"])
    np.testing.assert_array_equal(col["motor_angle_rad"], ticks["motor_angle"])
    np.testing.assert_array_equal(col["human_angle_1_rad"], ticks["human_angle"][:, 1])
    np.testing.assert_array_equal(col["faults"], ticks["faults"])
    np.testing.assert_array_equal(col["seq"], ticks["seq"])
    np.testing.assert_array_equal(col["latency_ns"], ticks["latency_ns"])


def test_cli_export_csv_and_sto_round_trip(log_path, tandem_cli, tmp_path):
    ticks = tandem.read_log(log_path).ticks
    csv, sto = tmp_path / "log.csv", tmp_path / "log.sto"
    r = run_cli(tandem_cli, "log", "export", log_path, "--csv", str(csv), "--sto", str(sto))
    assert f"wrote {len(ticks)} rows" in r.stdout
    check_table(*read_csv(csv), ticks)
    text = sto.read_text().splitlines()
    end = text.index("endheader")
    assert f"nRows={len(ticks)}" in text[:end] and "inDegrees=no" in text[:end]
    names = text[end + 1].split("\t")
    assert names[0] == "time" and names[1:] == tandem.log_tick_columns()[1:]
    data = np.loadtxt(str(sto), delimiter="\t", skiprows=end + 2, ndmin=2)
    check_table(["t_s"] + names[1:], data, ticks)


def test_module_export_and_no_overwrite(log_path, tandem_cli, tmp_path):
    ticks = tandem.read_log(log_path).ticks
    out = tmp_path / "m.csv"
    assert tandem.export_log(log_path, csv=str(out)) == {"csv": len(ticks)}
    check_table(*read_csv(out), ticks)
    before = out.read_bytes()
    with pytest.raises(tandem.DataError, match="exists"):
        tandem.export_log(log_path, csv=str(out))
    r = run_cli(tandem_cli, "log", "export", log_path, "--csv", str(out), check=False)
    assert r.returncode == 1 and "exists (give --force" in r.stderr
    assert out.read_bytes() == before
    run_cli(tandem_cli, "log", "export", log_path, "--csv", str(out), "--force")
    assert out.read_bytes() == before  # same log, same text
    r = run_cli(tandem_cli, "log", "export", log_path, check=False)
    assert r.returncode == 2  # no output given: a usage error
    r = run_cli(tandem_cli, "log", "export", log_path, "--csv", log_path, "--force", check=False)
    assert r.returncode == 2  # the output is the input


@pytest.mark.parametrize("damage", ["truncated", "flipped", "not_a_log"])
def test_corrupted_logs_are_data_errors(damage, log_path, tmp_path, tandem_cli):
    data = bytearray(open(log_path, "rb").read())
    if damage == "truncated":
        data = data[: len(data) - 100]
    elif damage == "flipped":
        data[len(data) // 2] ^= 0x40
    else:
        data = bytearray(b"time,torque\n0,1\n")
    p = tmp_path / "bad.tlog"
    p.write_bytes(bytes(data))
    with pytest.raises(tandem.DataError) as e:
        tandem.read_log(str(p))
    assert "bad.tlog" in str(e.value)
    r = run_cli(tandem_cli, "log", "export", str(p), "--csv", str(tmp_path / "x.csv"), check=False)
    assert r.returncode == 1 and str(e.value) in r.stderr
    assert not (tmp_path / "x.csv").exists()
