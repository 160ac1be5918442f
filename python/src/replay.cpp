// Offline replay (eval/replay.hpp, eval/replay_trial.hpp), run records (io/run_record.hpp) and the
// leave-one-subject-out benchmark of `tandem eval` (the same job: eval::run_eval_job) from Python.
#include <cmath>
#include <optional>
#include <set>
#include <stdexcept>

#include "bindings.hpp"
#include "tandem/eval/benchmark.hpp"
#include "tandem/eval/benchmark_report.hpp"
#include "tandem/eval/eval_job.hpp"
#include "tandem/eval/replay_trial.hpp"
#include "tandem/io/files.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "tandem/io/run_record.hpp"

namespace tandem::python {
namespace {

eval::C3dAngles parse_c3d_angles(const std::string& s) {
  if (s == "auto") return eval::C3dAngles::kAuto;
  if (s == "angle_points") return eval::C3dAngles::kAnglePoints;
  if (s == "markers") return eval::C3dAngles::kMarkers;
  throw std::invalid_argument("c3d_angles: expected auto, angle_points or markers, got \"" + s + "\"");
}

struct InputArgs {
  std::string prosthetic_side = "right", map, events, grf, grf_map, hip_angle_def = "hip_joint", c3d_angles = "auto";
  double velocity_cutoff_hz = 0, synth_load_n = 700, reference_speed = std::nan("");
};

eval::ReplayTrialOptions options(const InputArgs& a) {
  eval::ReplayTrialOptions o;
  o.map = a.map;
  o.events = a.events;
  o.grf = a.grf;
  o.grf_map = a.grf_map;
  o.sound_side = side_letter(a.prosthetic_side) == 'L' ? 'R' : 'L';  // the eval library takes the sound leg
  o.hip_angle_def = io::parse_hip_angle_def(a.hip_angle_def, "hip_angle_def");
  o.velocity_cutoff_hz = a.velocity_cutoff_hz;
  o.synth_load_n = a.synth_load_n;
  o.reference_speed = a.reference_speed;
  o.c3d_angles = parse_c3d_angles(a.c3d_angles);
  return o;
}

/// The replay inputs of a trial given as a file path, a Trial, SagittalKinematics or ReplayInputs.
eval::ReplayInputs inputs_of(py::handle trial, const InputArgs& a) {
  if (py::isinstance<eval::ReplayInputs>(trial)) return trial.cast<eval::ReplayInputs>();
  eval::ReplayTrialOptions o = options(a);
  if (py::isinstance<io::Trial>(trial)) return eval::replay_inputs_from_trial(trial.cast<const io::Trial&>(), o);
  if (py::isinstance<fit::SagittalKinematics>(trial))
    return eval::replay_inputs_from_markers(trial.cast<const fit::SagittalKinematics&>(), o);
  o.trial = trial.cast<std::string>();
  return eval::load_replay_trial(o);
}

py::dict samples_dict(const eval::ReplayInputs& in, double ratio) {
  const std::vector<Sample<double>> s = eval::make_samples<double>(in, ratio);
  const py::ssize_t n = static_cast<py::ssize_t>(s.size()), k = kMaxHumanJoints;
  py::array_t<double> t(n), thigh(n), load(n), ma(n), mv(n);
  py::array_t<std::uint32_t> seq(n);
  py::array_t<double> ha({n, k}), hv({n, k}), hc({n, k});
  auto pha = ha.mutable_unchecked<2>(), phv = hv.mutable_unchecked<2>(), phc = hc.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const Sample<double>& x = s[static_cast<std::size_t>(i)];
    t.mutable_at(i) = x.t;
    seq.mutable_at(i) = x.seq;
    for (py::ssize_t j = 0; j < k; ++j) {
      pha(i, j) = x.human_angle[j];
      phv(i, j) = x.human_velocity[j];
      phc(i, j) = x.human_accel[j];
    }
    thigh.mutable_at(i) = x.thigh_angle;
    load.mutable_at(i) = x.load_fz;
    ma.mutable_at(i) = x.motor_angle;
    mv.mutable_at(i) = x.motor_velocity;
  }
  return py::dict(py::arg("t") = t, py::arg("seq") = seq, py::arg("human_angle") = ha, py::arg("human_velocity") = hv,
                  py::arg("human_accel") = hc, py::arg("thigh_angle") = thigh, py::arg("load_fz") = load,
                  py::arg("motor_angle") = ma, py::arg("motor_velocity") = mv);
}

io::RunRecord replay(const std::string& params, py::handle trial, InputArgs a, const std::string& command) {
  eval::ReplayController<double> rc = eval::load_replay_controller<double>(params);
  a.hip_angle_def = io::to_string(rc.info.hip_angle_def);
  const eval::ReplayInputs in = inputs_of(trial, a);
  io::check_prosthetic_side(rc.info, io::side_of_letter(in.prosthetic_side),
                            std::string("prosthetic_side ") + io::to_string(io::side_of_letter(in.prosthetic_side)));
  eval::ReplayMeta meta;
  meta.params_path = params;
  meta.params_name = rc.info.name;
  meta.params_hash = rc.info.hash;
  meta.command = command;
  meta.transmission_ratio = rc.transmission_ratio;
  return eval::replay(*rc.controller, in, meta);
}

py::dict scores_dict(const eval::Scores& s) {
  return py::dict(py::arg("samples") = s.samples, py::arg("not_ready") = s.not_ready,
                  py::arg("samples_with_other_faults") = s.with_faults,
                  py::arg("samples_period_assumed") = s.period_assumed, py::arg("strides") = s.strides,
                  py::arg("peak_strides") = s.peak_strides, py::arg("coverage") = s.coverage(),
                  py::arg("rmse_deg") = s.rmse_deg, py::arg("r") = s.r,
                  py::arg("velocity_rmse_degps") = s.velocity_rmse_degps, py::arg("peak_error_deg") = s.peak_error_deg,
                  py::arg("peak_abs_error_deg") = s.peak_abs_error_deg, py::arg("timing_error_pct") = s.timing_error_pct,
                  py::arg("timing_abs_error_pct") = s.timing_abs_error_pct);
}

/// What evaluate() returns: the job's result (eval::run_eval_job, as `tandem eval` runs it).
struct Evaluation {
  eval::EvalJobResult job;
  const eval::BenchmarkResult& r() const { return job.result; }
};

Evaluation evaluate(const std::vector<std::string>& manifests, const std::vector<std::string>& c3d,
                    const std::vector<std::string>& methods, const std::vector<std::string>& params,
                    const std::string& clme_template, const std::string& mlcm_template,
                    const std::string& phase_template, const std::string& prosthetic_side,
                    const std::string& hip_angle_def, double velocity_cutoff_hz,
                    const std::optional<io::SagittalMarkerSet>& markers, const std::string& report, bool force,
                    const std::string& data_root, const std::string& command) {
  eval::EvalJob job;
  job.manifests = manifests;
  job.c3d = c3d;
  job.methods = methods;
  job.params = params;
  job.clme_template = clme_template;
  job.mlcm_template = mlcm_template;
  job.phase_template = phase_template;
  job.prosthetic_side = prosthetic_side;
  job.hip_angle_def = hip_angle_def;
  job.velocity_cutoff_hz = velocity_cutoff_hz;
  marker_names(markers, "evaluate", job.leg_markers, job.side_prefixes, job.pelvis_markers, job.max_marker_gap_s);
  job.report = report;
  job.force = force;
  job.data_root = data_root;
  job.command = command;
  Evaluation e;
  {
    py::gil_scoped_release nogil;  // the job touches no Python object
    e.job = eval::run_eval_job(job);
  }
  return e;
}

}  // namespace

py::object json_to_python(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

void marker_names(const std::optional<io::SagittalMarkerSet>& markers, const std::string& where,
                  std::vector<std::string>& leg, std::vector<std::string>& prefixes, std::vector<std::string>& pelvis,
                  double& max_gap_s) {
  if (!markers) return;
  const io::SagittalMarkerSet& m = *markers;
  max_gap_s = m.max_gap_s;
  if (m.pelvis_anterior.size() != 2 || m.pelvis_posterior.size() != 2)
    throw std::invalid_argument(where + ": markers: expected two anterior and two posterior pelvis markers");
  leg = {m.hip, m.knee, m.ankle};
  prefixes = {m.left_prefix, m.right_prefix};
  pelvis = {m.pelvis_anterior[0], m.pelvis_anterior[1], m.pelvis_posterior[0], m.pelvis_posterior[1]};
}

void bind_replay(py::module_& m) {
  py::class_<eval::ReplayInputs>(m, "ReplayInputs",
                                 "A recorded trial prepared for replay (SI, one entry per sample): what every controller "
                                 "is fed (sound hip and knee, prosthetic-side thigh and load, the measured knee).")
      .def_readwrite("source", &eval::ReplayInputs::source)
      .def_readwrite("t", &eval::ReplayInputs::t)
      .def_property("prosthetic_side", [](const eval::ReplayInputs& x) { return std::string(1, x.prosthetic_side); },
                    [](eval::ReplayInputs& x, const std::string& s) { x.prosthetic_side = side_letter(s); })
      .def_readwrite("sound_hip", &eval::ReplayInputs::sound_hip)
      .def_readwrite("sound_knee", &eval::ReplayInputs::sound_knee)
      .def_readwrite("sound_hip_velocity", &eval::ReplayInputs::sound_hip_velocity)
      .def_readwrite("sound_knee_velocity", &eval::ReplayInputs::sound_knee_velocity)
      .def_readwrite("sound_hip_accel", &eval::ReplayInputs::sound_hip_accel)
      .def_readwrite("sound_knee_accel", &eval::ReplayInputs::sound_knee_accel)
      .def_readwrite("thigh", &eval::ReplayInputs::thigh)
      .def_readwrite("load", &eval::ReplayInputs::load)
      .def_readwrite("knee", &eval::ReplayInputs::knee)
      .def_readwrite("knee_velocity", &eval::ReplayInputs::knee_velocity)
      .def_readwrite("progression", &eval::ReplayInputs::progression)
      .def_readwrite("reference_speed", &eval::ReplayInputs::reference_speed)
      .def_readwrite("notes", &eval::ReplayInputs::notes)
      .def_property_readonly(
          "events",
          [](const eval::ReplayInputs& x) {
            py::list out;
            for (const auto& e : x.events)
              out.append(py::make_tuple(e.t, std::string(1, e.side),
                                        e.kind == eval::GaitEvent::kHeelStrike ? "heel_strike" : "toe_off"));
            return out;
          },
          "(t, 'L'|'R', 'heel_strike'|'toe_off')")
      .def("validate", &eval::ReplayInputs::validate)
      .def("samples", &samples_dict, py::arg("transmission_ratio"),
           "The Sample of every recorded sample as numpy arrays (eval::make_samples): the keyword arguments of "
           "Controller.step_many; motor_angle = knee x transmission_ratio.");
  m.def(
      "_replay_inputs",
      [](py::handle trial, const InputArgs& a) { return inputs_of(trial, a); }, py::arg("trial"), py::arg("args"));

  py::class_<InputArgs>(m, "_InputArgs")
      .def(py::init<>())
      .def_readwrite("prosthetic_side", &InputArgs::prosthetic_side)
      .def_readwrite("map", &InputArgs::map)
      .def_readwrite("events", &InputArgs::events)
      .def_readwrite("grf", &InputArgs::grf)
      .def_readwrite("grf_map", &InputArgs::grf_map)
      .def_readwrite("hip_angle_def", &InputArgs::hip_angle_def)
      .def_readwrite("c3d_angles", &InputArgs::c3d_angles)
      .def_readwrite("velocity_cutoff_hz", &InputArgs::velocity_cutoff_hz)
      .def_readwrite("synth_load_n", &InputArgs::synth_load_n)
      .def_readwrite("reference_speed", &InputArgs::reference_speed);

  py::class_<io::RunRecord>(m, "RunRecord",
                            "One replay or simulation run (the run directory `tandem report` reads): columns with their "
                            "unit in the name, metrics, events, notes.")
      .def_readonly("kind", &io::RunRecord::kind)
      .def_readonly("controller", &io::RunRecord::controller)
      .def_readonly("params_path", &io::RunRecord::params_path)
      .def_readonly("params_name", &io::RunRecord::params_name)
      .def_readonly("params_hash", &io::RunRecord::params_hash)
      .def_readonly("input", &io::RunRecord::input)
      .def_readonly("command", &io::RunRecord::command)
      .def_readonly("notes", &io::RunRecord::notes)
      .def_readonly("metrics", &io::RunRecord::metrics)
      .def_readonly("column_names", &io::RunRecord::columns, "column names (unit suffixes), column_names[0] == 't_s'")
      .def_readonly("series", &io::RunRecord::series, "rows x columns, in column_names order")
      .def_property_readonly(
          "events",
          [](const io::RunRecord& r) {
            py::list out;
            for (const auto& e : r.events) out.append(py::make_tuple(e.t, std::string(1, e.side), e.kind));
            return out;
          },
          "(t, 'L'|'R', 'heel_strike'|'toe_off')")
      .def("column", &io::RunRecord::column, py::arg("name"))
      .def_property_readonly(
          "columns",
          [](const io::RunRecord& r) {
            py::dict d;
            for (std::size_t c = 0; c < r.columns.size(); ++c)
              d[py::str(r.columns[c])] = Eigen::VectorXd(r.series.col(static_cast<Eigen::Index>(c)));
            return d;
          },
          "{column name: numpy array}, e.g. columns['torque_nm'] (a copy)")
      .def(
          "write",
          [](const io::RunRecord& r, const std::string& dir, bool force) {
            io::write_run(dir, r, force ? io::Overwrite::kReplace : io::Overwrite::kRefuse);
          },
          py::arg("dir"), py::kw_only(), py::arg("force") = false,
          "Writes run.json and timeseries.csv (the directory `tandem report` reads); an existing directory is an "
          "error unless force=True (which replaces only a run directory).")
      .def("__repr__", [](const io::RunRecord& r) {
        return "<RunRecord " + r.kind + " " + r.controller + " '" + r.params_name + "' over '" + r.input + "', " +
               std::to_string(r.series.rows()) + " rows>";
      });
  m.def("read_run", &io::read_run, py::arg("dir"), "Reads a run directory (tandem replay / tandem sim --out).");
  m.def("_replay", &replay, py::arg("params"), py::arg("trial"), py::arg("args"), py::arg("command"));

  py::class_<Evaluation>(m, "Evaluation", "The result of evaluate(): the leave-one-subject-out benchmark.")
      .def_property_readonly("table", [](const Evaluation& e) { return eval::benchmark_table(e.r()); },
                             "the per-subject and summary tables, as tandem eval prints them")
      .def_property_readonly("subjects", [](const Evaluation& e) { return e.r().subjects; })
      .def_property_readonly("methods", [](const Evaluation& e) {
                               std::vector<std::string> ids;
                               for (const auto& meth : e.job.methods) ids.push_back(meth.id);
                               return ids;
                             })
      .def_property_readonly("trials", [](const Evaluation& e) { return e.r().trials; }, "trial sides scored")
      .def_property_readonly("strides", [](const Evaluation& e) { return e.r().strides; })
      .def_property_readonly("notes", [](const Evaluation& e) { return e.r().notes; })
      .def_property_readonly("method_seconds", [](const Evaluation& e) { return e.r().method_seconds; })
      .def_property_readonly("report_html", [](const Evaluation& e) { return e.job.report_html; })
      .def_property_readonly("report_warnings", [](const Evaluation& e) { return e.job.report_warnings; })
      .def_property_readonly(
          "summary",
          [](const Evaluation& e) {
            py::dict d;
            for (const auto& o : e.r().outputs)
              d[py::str(o.output.key)] =
                  py::dict(py::arg("label") = o.output.label, py::arg("method") = o.method, py::arg("fitted") = o.fitted,
                           py::arg("subjects_scored") = o.subjects_scored, py::arg("mean") = scores_dict(o.mean),
                           py::arg("sd") = scores_dict(o.sd), py::arg("pooled") = scores_dict(o.pooled));
            return d;
          },
          "{output key: label, method, mean and sd over subjects, pooled scores}")
      .def_property_readonly(
          "per_subject",
          [](const Evaluation& e) {
            py::list out;
            for (const auto& s : e.r().per_subject) {
              py::dict sc;
              for (std::size_t k = 0; k < s.outputs.size(); ++k)
                sc[py::str(e.r().outputs[k].output.key)] = scores_dict(s.outputs[k]);
              out.append(py::dict(py::arg("subject") = s.subject, py::arg("trials") = s.trials,
                                  py::arg("strides") = s.strides, py::arg("scores") = sc));
            }
            return out;
          })
      .def_property_readonly(
          "json",
          [](const Evaluation& e) { return json_to_python(e.job.to_json().dump()); },
          "what `tandem eval --json` prints, as a dict")
      .def_property_readonly("folds", [](const Evaluation& e) {
        py::list out;
        for (const auto& f : e.r().folds)
          out.append(py::dict(py::arg("held_out") = f.held_out, py::arg("train_subjects") = f.train_subjects,
                              py::arg("train_trials") = f.train_trials, py::arg("train_strides") = f.train_strides,
                              py::arg("test_trials") = f.test_trials, py::arg("notes") = f.notes));
        return out;
      });
  m.def("_evaluate", &evaluate, py::arg("manifests"), py::arg("c3d"), py::arg("methods"), py::arg("params"),
        py::arg("clme_template"), py::arg("mlcm_template"), py::arg("phase_template"), py::arg("prosthetic_side"),
        py::arg("hip_angle_def"), py::arg("velocity_cutoff_hz"), py::arg("markers"), py::arg("report"),
        py::arg("force"), py::arg("data_root"), py::arg("command"));
}

}  // namespace tandem::python
