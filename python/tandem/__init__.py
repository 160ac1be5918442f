"""tandem: coordination-based control of powered knee prostheses (CLME, MLCM, FSM) from Python.

The compiled module (tandem._tandem) binds the C++ libraries the command-line program uses, so a
controller stepped from Python runs the same step() as the device, replay and training are the
same functions as ``tandem replay`` and ``tandem fit``, and errors carry the same messages. SI units
throughout (rad, rad/s, N, N m, s); docs/python.md.

    import tandem
    ctl = tandem.load_controller("params/fsm/default_knee.json")
    out = ctl.step_many(t, knee_angle=knee, knee_velocity=dknee, load_fz=load)
    out["torque"], tandem.Fault.names(out["faults"][0])

tandem.osl adapts a controller to the Open Source Leg's conventions.
"""
from __future__ import annotations

import dataclasses
import enum
import json
import math
import os
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _location, _tandem
from ._tandem import (  # noqa: F401  (re-exported)
    AnalogChannel,
    C3dFile,
    Channel,
    ClmeTraining,
    ColumnMap,
    Command,
    Controller,
    DataError,
    Error,
    Evaluation,
    Event,
    GaitCycle,
    MlcmGroup,
    MlcmTraining,
    ParamError,
    ReplayInputs,
    RunRecord,
    SagittalKinematics,
    SagittalMarkerSet,
    StorageFile,
    Trial,
    TrialManifest,
    TrialSpec,
    add_thigh_inclination,
    add_velocities,
    angular_velocity,
    c3d_to_trial,
    column_map,
    correlation,
    derivative,
    detect_contacts,
    events_from_grf,
    FAULT_BIT_COUNT,
    export_log,
    fault_bits,
    fault_log_kinds,
    fault_name,
    gait_cycles,
    hip_joint_from_thigh,
    interpolate,
    is_uniform,
    log_record_dtype,
    log_tick_columns,
    lowpass,
    mlcm_groups_from_markers,
    normalise_cycle,
    normalise_cycles,
    opensim_ik_map,
    plugin_gait_map,
    plugin_gait_suffix,
    progression_speed,
    read_c3d,
    read_events_csv,
    read_manifest,
    read_mlcm_groups,
    read_run,
    read_storage,
    read_table,
    resample,
    rmse,
    sagittal_from_markers,
    supervisor_modes,
    thigh_inclination,
    tracking_error,
    uniform_grid,
)

__version__: str = _tandem.__version__
FOOT_STRIKE: str = _tandem.FOOT_STRIKE
FOOT_OFF: str = _tandem.FOOT_OFF

PathLike = Union[str, "os.PathLike[str]"]


# ---- names of fault bits and supervisor modes (from the C++ core: one list) -----------------------

def _fault_names(cls: type, mask: int) -> list[str]:
    """The names of the bits raised in `mask` (as in logs and parameter files), lowest bit first."""
    mask = int(mask)
    if mask < 0 or mask > 0xFFFFFFFF:
        raise ValueError(f"fault mask: expected a 32-bit unsigned value, got {mask}")
    out = []
    for b in range(32):
        if mask & (1 << b):
            out.append(_tandem.fault_name(1 << b) if b < _tandem.FAULT_BIT_COUNT else f"unknown_bit_{b}")
    return out


Fault = enum.IntFlag("Fault", [(name.upper(), bit) for name, bit in _tandem.fault_bits()], module=__name__)
Fault.__doc__ = ("Fault bits of Command.faults (tandem/core/types.hpp): tandem.Fault.STALE_INPUT, ...; "
                 "Fault.names(mask) lists the names of a mask's bits.")
Fault.names = classmethod(_fault_names)  # type: ignore[attr-defined]

SupervisorMode = enum.IntEnum("SupervisorMode", [(name.upper(), v) for name, v in _tandem.supervisor_modes()],
                              module=__name__)
SupervisorMode.__doc__ = "Modes of the safety supervisor (Command.supervisor_mode, Controller.mode)."


# ---- where parameter files are found ---------------------------------------------------------------

def _data_root() -> str:
    """The folder of the bundled presets (params/) and data (data/): <prefix>/share/tandem for an
    installed package, the source tree for the build tree's package."""
    if _location.SHARE_DIR:
        return os.path.normpath(str(Path(__file__).resolve().parent / _location.SHARE_DIR))
    return str(_location.SOURCE_DIR or "")


def resource_path(relative: PathLike) -> str:
    """A file argument resolved by the tandem program's rule (io::resolve_input in C++,
    docs/parameter_files.md): "preset:<method>/<name>" is the bundled parameter file
    params/<method>/<name>.json (an unknown preset is a ValueError listing the bundled ones),
    "data:<path>" the bundled data file data/<path>; any other path as given when it exists (from the
    working directory, or absolute), else the same path inside the installed share/tandem (after
    ``cmake --install``) or the source tree (from a build), else unchanged (the error that follows
    names it). Parameter-file arguments go through this, so "params/fsm/default_knee.json" works
    from any folder."""
    return _tandem._resolve_input(str(relative), _data_root(), True)


# ---- controllers -------------------------------------------------------------------------------------

def load_controller(path: PathLike, supervisor: Union[None, bool, PathLike] = None,
                    rate_hz: Optional[float] = None) -> Controller:
    """A controller from its parameter file (any method: clme, mlcm, fsm, and new ones through the same
    loader).

    supervisor: None or False: the bare controller (what ``tandem replay`` runs); True: behind its
    safety supervisor with the parameter file's "supervisor" block, else the defaults; a path: behind
    the supervisor of that file (what ``tandem run --supervisor`` and the C ABI run). A supervised
    controller starts disabled (zero torque): call enable() (soft start). rate_hz: the control rate
    (default: the file's control_rate); it must be one the file declares (control_rate,
    control_rate_range), as for ``tandem run`` and the C ABI. With a supervisor every step is one
    period 1/rate_hz. Errors: ParamError / DataError with the C++ message (file, field, problem)."""
    p = resource_path(path)
    if supervisor is None or supervisor is False:
        return Controller._load(p, False, "", None if rate_hz is None else float(rate_hz))
    sup = "" if supervisor is True else resource_path(supervisor)
    return Controller._load(p, True, sup, None if rate_hz is None else float(rate_hz))


# ---- readers -----------------------------------------------------------------------------------------

MapArg = Union[None, str, Mapping[str, Any], ColumnMap]


def _map_arg(map: MapArg) -> Union[None, str, ColumnMap]:
    if map is None or isinstance(map, ColumnMap):
        return map
    if isinstance(map, Mapping):
        return json.dumps(map)
    m = str(map)
    if m.startswith("builtin:") or m.lstrip().startswith("{"):
        return m
    return resource_path(m)


def read_trial(path: PathLike, map: MapArg = None, events: Optional[PathLike] = None) -> Trial:
    """A recorded trial from a CSV (with a column map), OpenSim .mot/.sto or C3D file.

    map: a column map (docs/data_formats.md) as a dict, JSON text, a map file, a built-in name
    ("builtin:opensim_ik:+1", "builtin:opensim_ik:-1", "builtin:plugin_gait[:SUFFIX]") or a ColumnMap.
    Required for CSV and .mot/.sto (nothing is guessed from column names); for C3D the default is the
    Plug-in-Gait angle points when the file has them (suffix detected, pelvis tilt when present),
    else no channels (marker files: sagittal_from_markers). events: an events CSV (time_s, side,
    event) or a C3D file whose events are added. Returns a Trial: time in s, channels in SI
    (Channel.unit), events, analog channels, metadata. DataError names the file and the place."""
    return _tandem._read_trial(resource_path(path), _map_arg(map), None if events is None else resource_path(events))


def _input_args(prosthetic_side: str, map: MapArg, events: Optional[PathLike], grf: Optional[PathLike],
                grf_map: Optional[PathLike], hip_angle_def: str, velocity_cutoff_hz: float,
                synth_load_n: float, reference_speed: float, c3d_angles: str) -> Any:
    a = _tandem._InputArgs()
    a.prosthetic_side = prosthetic_side
    m = _map_arg(map)
    if isinstance(m, ColumnMap):
        raise TypeError("replay: map must be a map file, JSON text, a dict or a builtin name")
    if m is not None and m.lstrip().startswith("{"):
        raise TypeError("replay: map must be a map file or a builtin name (write JSON maps to a file)")
    a.map = m or ""
    a.events = "" if events is None else str(events)
    a.grf = "" if grf is None else str(grf)
    a.grf_map = "" if grf_map is None else str(grf_map)
    a.hip_angle_def = hip_angle_def
    a.velocity_cutoff_hz = float(velocity_cutoff_hz)
    a.synth_load_n = float(synth_load_n)
    a.reference_speed = float(reference_speed)
    a.c3d_angles = c3d_angles
    return a


TrialArg = Union[PathLike, Trial, SagittalKinematics, ReplayInputs]


def replay_inputs(trial: TrialArg, prosthetic_side: str = "right", *, map: MapArg = None, events: Optional[PathLike] = None,
                  grf: Optional[PathLike] = None, grf_map: Optional[PathLike] = None,
                  hip_angle_def: str = "hip_joint", velocity_cutoff_hz: float = 0.0, synth_load_n: float = 700.0,
                  reference_speed: float = math.nan, c3d_angles: str = "auto") -> ReplayInputs:
    """A trial prepared for replay as ``tandem replay`` prepares it (docs/replay.md, "Inputs"): a file
    (per-format default map, events and GRF found beside it, a load synthesised from the events when
    there is no GRF), a Trial, or marker kinematics. prosthetic_side: the replaced leg, left or right
    (also l, r, any case; default right, as every command), the other leg is the sound side. hip_angle_def: the MLCM hip input (hip_joint or thigh_inclination)."""
    t = resource_path(trial) if isinstance(trial, (str, os.PathLike)) else trial
    return _tandem._replay_inputs(t, _input_args(prosthetic_side, map, events, grf, grf_map, hip_angle_def,
                                                 velocity_cutoff_hz, synth_load_n, reference_speed, c3d_angles))


def replay(params: PathLike, trial: TrialArg, prosthetic_side: str = "right", *, map: MapArg = None,
           events: Optional[PathLike] = None, grf: Optional[PathLike] = None, grf_map: Optional[PathLike] = None,
           velocity_cutoff_hz: float = 0.0, synth_load_n: float = 700.0, reference_speed: float = math.nan,
           c3d_angles: str = "auto") -> RunRecord:
    """``tandem replay``: the controller of `params` driven sample by sample through its real step()
    over a recorded trial (open loop), with the metrics of both papers. Returns a RunRecord: columns
    (dict of numpy arrays, units in the names: t_s, knee_measured_deg, ref_angle_deg, torque_nm, ...),
    metrics (dict), events, notes; RunRecord.write(dir) writes the run directory ``tandem report``
    reads. The hip input follows the parameter file's hip_angle_def. prosthetic_side: the replaced leg
    (left or right, default right); a parameter file recording the other side is a ParamError."""
    p = resource_path(params)
    t = resource_path(trial) if isinstance(trial, (str, os.PathLike)) else trial
    a = _input_args(prosthetic_side, map, events, grf, grf_map, "hip_joint", velocity_cutoff_hz, synth_load_n,
                    reference_speed, c3d_angles)
    return _tandem._replay(p, t, a, f"tandem.replay({str(params)!r}, {str(trial) if isinstance(t, str) else '<trial>'!r})")


# ---- simulation --------------------------------------------------------------------------------------

def _scenario_arg(scenario: PathLike) -> str:
    s = str(scenario)
    # a scenario name ("steady", "speed_ramp", ...) stays a name; a file goes through resource_path
    if os.path.splitext(s)[1] or ":" in s or os.sep in s:
        return resource_path(s)
    return s


def simulate(controller: Optional[str] = None, params: Optional[PathLike] = None, scenario: PathLike = "steady",
             faults: Iterable[str] = (), *, level: int = 1, seed: int = 1, rate_hz: float = 0.0,
             body_mass: float = 75.0, prosthetic_side: str = "right", out: Optional[PathLike] = None,
             force: bool = False, supervisor: Optional[PathLike] = None) -> dict:
    """``tandem sim``: one closed-loop simulation of a controller stack (the controller behind its
    supervisor, at its paper's actuator) on a scenario, with optional faults (docs/simulation.md). The
    same function as the command line (runtime::run_sim_job), so the same checks and messages.

    controller: clme, mlcm, fsm or phase (default: the params file's method); params: a parameter
    file or preset:<method>/<name> (default: the controller's preset); scenario: a scenario name
    (steady, ...; ``tandem sim --help`` lists them) or an angle CSV / C3D / .mot file; faults: specs
    KIND[:CHANNEL]@T0-T1[=VALUE] (then a fault-free baseline runs first, for the recovery times);
    level: 1 (knee plant; level 2, the MuJoCo walker, is the program's); rate_hz: control rate (0: the
    file's control_rate); prosthetic_side: the simulated leg, left or right; out: the run directory to
    write (run.json + timeseries.csv, what ``tandem report`` reads; None: a temporary one, removed
    afterwards); force: replace an existing run directory; supervisor: a supervisor file.

    Returns what ``tandem sim --json`` prints: {"run_dir" (None without out), "controller", "params",
    "scenario", "rate_hz", "transmission_ratio", "metrics" (non-finite values None), "faults" (one
    outcome per fault), "fault_summary", "fault_bits"}. Bad options: ValueError with the command
    line's message ("--scenario: unknown scenario ..."); bad files: ParamError / DataError."""
    args = [f"{k}={v!r}" for k, v in (("controller", controller), ("params", params), ("scenario", scenario))
            if v is not None]
    if faults:
        args.append(f"faults={list(faults)!r}")
    command = f"tandem.simulate({', '.join(args)})"
    common = dict(controller=controller or "", params="" if params is None else resource_path(params),
                  scenario=_scenario_arg(scenario), faults=[str(f) for f in faults], level=int(level), seed=int(seed),
                  rate_hz=float(rate_hz), body_mass=float(body_mass), prosthetic_side=str(prosthetic_side),
                  force=bool(force), supervisor="" if supervisor is None else resource_path(supervisor),
                  data_root=_data_root(), command=command)
    if out is not None:
        return _tandem._simulate(out=str(out), **common)
    import tempfile
    with tempfile.TemporaryDirectory(prefix="tandem_sim_") as tmp:
        result = _tandem._simulate(out=os.path.join(tmp, "run"), **common)
    result["run_dir"] = None
    return result


# ---- training ----------------------------------------------------------------------------------------

def fit_clme(trials: Union[PathLike, Sequence[Trial]], subjects: Optional[Sequence[str]] = None,
             prosthetic_side: Optional[str] = None, *, template: PathLike = "params/clme/vallery2009_level.json",
             process_noise: float = 0.0, cross_validate: bool = True, velocity_cutoff_hz: float = 0.0,
             names: Optional[Sequence[str]] = None) -> ClmeTraining:
    """``tandem fit clme``: CLME (BLUE of Vallery et al., Eq. 2-6) from recorded trials: sound hip and
    knee to the prosthetic knee, the Kalman measurement noise from the residuals, every other field
    from `template`; in-sample and leave-one-subject-out scores (raw Eq. 1 and Kalman-filtered through
    the real-time step). trials: a manifest (JSON: subject, file, map per trial) or a list of Trial
    with one subject each. prosthetic_side: left, right (also l, r) or both (default: the manifest's,
    else right); ClmeTraining.save records it in the file (both: "any").
    process_noise: Kalman q in rad^2/s^3 (0: the template's). ClmeTraining.save(path) writes the file."""
    if isinstance(trials, (str, os.PathLike)):
        man = read_manifest(str(trials))
        subjects = [s.subject for s in man.trials]
        names = [s.name for s in man.trials]
        prosthetic_side = prosthetic_side or man.prosthetic_side
        trials = [read_trial(s.file, s.map) for s in man.trials]
    if subjects is None:
        raise ValueError("fit_clme: give one subject per trial (or a manifest)")
    if not prosthetic_side:
        prosthetic_side = "right"
    return _tandem._fit_clme(list(trials), list(subjects), list(names or []), prosthetic_side,
                             resource_path(template), float(process_noise), bool(cross_validate),
                             float(velocity_cutoff_hz))


def fit_mlcm(groups: Sequence[MlcmGroup], *, template: PathLike = "params/mlcm/lv2024_subject1.json",
             lag_subdivisions: int = 1, fit_lag_model: bool = True, lag_fallback_to_template: bool = True,
             hip_range_deg: Optional[tuple[float, float]] = None,
             knee_range_deg: Optional[tuple[float, float]] = None) -> MlcmTraining:
    """``tandem fit mlcm``: MLCM (Lv et al., Eq. 1-9) from training groups (mlcm_groups_from_markers,
    read_mlcm_groups, or MlcmGroup): per group the motion lag (Fig. 4), Phi over all groups, and Eq. 9's
    A0..A2 (the template's, with a note, when the fitted ones give a lag <= 0 somewhere in the speed and
    period ranges, unless lag_fallback_to_template=False); the hip range from the groups' hip angles
    (hip_range_deg overrides it), the speed range from their speeds, the leg length from their
    metadata; the knee range and every untrained field from `template`. MlcmTraining.save(path,
    hip_angle_def) writes the file."""
    return _tandem._fit_mlcm(list(groups), resource_path(template), int(lag_subdivisions), bool(fit_lag_model),
                             bool(lag_fallback_to_template), hip_range_deg, knee_range_deg)


def cross_validate_mlcm(groups: Sequence[MlcmGroup], *, template: PathLike = "params/mlcm/lv2024_subject1.json",
                        fold_keys: Optional[Sequence[str]] = None, lag_subdivisions: int = 1,
                        fit_lag_model: bool = True, hip_range_deg: Optional[tuple[float, float]] = None,
                        knee_range_deg: Optional[tuple[float, float]] = None) -> dict:
    """``tandem fit mlcm --cv``: leave one group out (or, with fold_keys, every group of a key, e.g. a
    subject, at once); each held-out knee predicted from its hip by the others' fit. Returns
    {"groups": [...], "rmse_deg": pooled, "rmse_deg_interior": without the lowest and highest speed}."""
    return _tandem._cross_validate_mlcm(list(groups), resource_path(template),
                                        None if fold_keys is None else list(fold_keys), int(lag_subdivisions),
                                        bool(fit_lag_model), hip_range_deg, knee_range_deg)


def _job_input(p: PathLike) -> str:
    """A file argument of a job (fit_phase, evaluate): preset: and data: names go to the job as the
    program passes them (so its JSON, notes and inputs are the program's), other paths through
    resource_path."""
    s = str(p)
    return s if s.startswith(("preset:", "data:")) else resource_path(s)


def fit_phase(c3d: Iterable[PathLike] = (), trials: Iterable[PathLike] = (), *,
              subjects: Optional[Sequence[str]] = None, template: PathLike = "preset:phase/schreiber2019",
              prosthetic_side: str = "both", hip_angle_def: str = "thigh_inclination",
              markers: Optional[SagittalMarkerSet] = None, harmonics: int = 4, no_load_cell: bool = False,
              no_toe_off: bool = False, cv: bool = False, cv_by: str = "subject", output: Optional[PathLike] = None,
              force: bool = False, name: str = "phase_fit", data_source: str = "") -> dict:
    """``tandem fit phase``: the phase estimator (docs/phase.md) fitted on C3D marker trials (angles from
    the lateral leg and pelvis markers; markers: their names) and other trials (angle CSV, .mot,
    Plug-in-Gait C3D, read as replay does; subjects: one per trial or one for all, default the file
    name up to its first '_'), each once per prosthetic side (left, right or both); the same job as the
    command line (eval::run_phase_fit_job), so the same checks and messages. template gives every
    untrained field; cv: also leave one subject (cv_by="subject") or file ("file") out through the
    real-time step. output: the parameter file to write (an existing one is refused unless
    force=True). Returns what ``tandem fit phase --json`` prints, as a dict."""
    return _tandem._fit_phase([_job_input(c) for c in c3d], [_job_input(t) for t in trials], list(subjects or []),
                              _job_input(template), prosthetic_side, hip_angle_def, markers, int(harmonics),
                              bool(no_load_cell), bool(no_toe_off), bool(cv), cv_by,
                              "" if output is None else str(output), bool(force), name, data_source, _data_root())


def evaluate(manifests: Iterable[PathLike] = (), c3d: Iterable[PathLike] = (), *,
             methods: Optional[Iterable[str]] = None, params: Iterable[PathLike] = (),
             clme_template: PathLike = "preset:clme/vallery2009_level",
             mlcm_template: PathLike = "preset:mlcm/lv2024_subject1",
             phase_template: PathLike = "preset:phase/schreiber2019", prosthetic_side: str = "",
             hip_angle_def: str = "thigh_inclination", velocity_cutoff_hz: float = 0.0,
             markers: Optional[SagittalMarkerSet] = None, report: Optional[PathLike] = None,
             force: bool = False) -> Evaluation:
    """``tandem eval``: the leave-one-subject-out benchmark of every knee estimator (docs/evaluation.md),
    the same job as the command line (eval::run_eval_job), so the same checks and messages.
    Trials from manifests and C3D marker trials (markers: their marker names, C3D only); methods:
    standard method ids (mean_curve, clme, mlcm, phase; default all); params: parameter files scored
    without fitting; the templates give the fitted methods' untrained fields. report: a folder for the
    HTML page (an existing one is refused unless force=True). Returns an Evaluation: table (as tandem
    eval prints it), summary, per_subject, folds, json (what ``tandem eval --json`` prints)."""
    ms, cs = [str(m) for m in manifests], [str(c) for c in c3d]
    command = f"tandem.evaluate(manifests={ms!r}, c3d={cs!r})"
    return _tandem._evaluate([_job_input(m) for m in ms], [_job_input(c) for c in cs], list(methods or []),
                             [_job_input(p) for p in params], _job_input(clme_template), _job_input(mlcm_template),
                             _job_input(phase_template), prosthetic_side,
                             hip_angle_def, float(velocity_cutoff_hz), markers, "" if report is None else str(report),
                             bool(force), _data_root(), command)


# ---- run logs ----------------------------------------------------------------------------------------

FAULT_EVENT_DTYPE = np.dtype([("t", "<f8"), ("seq", "<u4"), ("tick", "<u8"), ("kind", "U16"), ("cause", "<u4"),
                              ("value", "<f8")])


@dataclasses.dataclass
class Log:
    """A run log (``tandem run --log``): header, every record as a structured array
    (log_record_dtype()), the tick records, and the supervisor fault events (kind name, cause bits,
    value). Fields in SI, named as in runtime/log.hpp."""
    header: dict
    records: np.ndarray
    ticks: np.ndarray
    events: np.ndarray


_FAULT_LOG_KINDS = dict((v, n) for n, v in _tandem.fault_log_kinds())


def read_log(path: PathLike) -> Log:
    """Reads a binary run log (DataError for a missing, truncated, unclosed or corrupt file, naming the
    byte offset or record). ticks: the records of kind 0 (sample in, command out, timing); events:
    the supervisor fault-log entries (record kind 1: faults = cause, phase = kind, torque = value)."""
    header, records = _tandem._read_log(resource_path(path))
    ticks = records[records["kind"] == 0]
    f = records[records["kind"] == 1]
    events = np.empty(len(f), dtype=FAULT_EVENT_DTYPE)
    events["t"] = f["t"]
    events["seq"] = f["seq"]
    events["tick"] = f["tick"]
    events["kind"] = [_FAULT_LOG_KINDS.get(int(k), "unknown") for k in f["phase"]]
    events["cause"] = f["faults"]
    events["value"] = f["torque"]
    return Log(header=header, records=records, ticks=ticks, events=events)


__all__ = [n for n in dir() if not n.startswith("_") and n not in {
    "annotations", "dataclasses", "enum", "json", "math", "os", "np", "Path", "Any", "Iterable", "Mapping",
    "Optional", "Sequence", "Union", "PathLike", "MapArg", "TrialArg"}]
