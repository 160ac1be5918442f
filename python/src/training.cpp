// Training from Python: the CLME pipeline of `tandem fit clme` (eval/clme_training.hpp) and the MLCM
// pipeline of `tandem fit mlcm` / `tandem eval` (eval/mlcm_training.hpp, fit/mlcm_fit.hpp), their
// training groups and cross-validation, and writing the parameter files; the phase fit of `tandem fit
// phase` (the same job: eval::run_phase_fit_job).
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>

#include "bindings.hpp"
#include "tandem/io/files.hpp"
#include "tandem/eval/clme_training.hpp"
#include "tandem/eval/mlcm_training.hpp"
#include "tandem/eval/phase_job.hpp"
#include "tandem/fit/cross_validation.hpp"
#include "tandem/fit/mlcm_strides.hpp"
#include "tandem/io/mlcm_groups.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/params_mlcm.hpp"

namespace tandem::python {
namespace {

/// tandem.fit_phase: the job of `tandem fit phase`, its result as the dict `--json` prints.
py::object fit_phase(const std::vector<std::string>& c3d, const std::vector<std::string>& trials,
                     const std::vector<std::string>& subjects, const std::string& template_file,
                     const std::string& prosthetic_side, const std::string& hip_angle_def,
                     const std::optional<io::SagittalMarkerSet>& markers, int harmonics, bool no_load_cell,
                     bool no_toe_off, bool cv, const std::string& cv_by, const std::string& output, bool force,
                     const std::string& name, const std::string& data_source, const std::string& data_root) {
  eval::PhaseFitJob job;
  job.c3d = c3d;
  job.trials = trials;
  job.subjects = subjects;
  job.template_file = template_file;
  job.prosthetic_side = prosthetic_side;
  job.hip_angle_def = hip_angle_def;
  marker_names(markers, "fit_phase", job.leg_markers, job.side_prefixes, job.pelvis_markers, job.max_marker_gap_s);
  job.harmonics = harmonics;
  job.no_load_cell = no_load_cell;
  job.no_toe_off = no_toe_off;
  job.cv = cv;
  job.cv_by = cv_by;
  job.output = output;
  job.force = force;
  job.name = name;
  job.data_source = data_source;
  job.data_root = data_root;
  return run_job_to_python([&] { return eval::run_phase_fit_job(job); });
}

py::dict scores_dict(const eval::ClmeScores& s) {
  return py::dict(py::arg("samples") = s.samples, py::arg("rmse_angle_deg") = s.rmse_angle_deg,
                  py::arg("rmse_velocity_degps") = s.rmse_velocity_degps, py::arg("r_angle") = s.r_angle,
                  py::arg("r_velocity") = s.r_velocity, py::arg("samples_with_faults") = s.samples_with_faults);
}

py::list trial_scores(const std::vector<eval::ClmeTrialScores>& v) {
  py::list out;
  for (const auto& t : v)
    out.append(py::dict(py::arg("name") = t.name, py::arg("subject") = t.subject, py::arg("raw") = scores_dict(t.raw),
                        py::arg("kalman") = scores_dict(t.kalman)));
  return out;
}

/// The result of fit_clme, with the template it was trained from (save() writes the file).
struct ClmeTraining {
  eval::ClmeTrainingResult r;
  std::string template_path;
  std::size_t trials = 0;
  std::string prosthetic_side;
};

ClmeTraining train_clme(const std::vector<io::Trial>& trials, const std::vector<std::string>& subjects,
                        const std::vector<std::string>& names, const std::string& side, const std::string& template_path,
                        double process_noise, bool cross_validate, double velocity_cutoff_hz) {
  if (trials.empty()) throw std::invalid_argument("fit_clme: no trials");
  if (subjects.size() != trials.size())
    throw std::invalid_argument("fit_clme: one subject per trial (" + std::to_string(trials.size()) + " trials, " +
                                std::to_string(subjects.size()) + " subjects)");
  if (!names.empty() && names.size() != trials.size()) throw std::invalid_argument("fit_clme: one name per trial");
  if (!(velocity_cutoff_hz >= 0)) throw std::invalid_argument("fit_clme: velocity_cutoff_hz: expected >= 0 Hz");
  if (!(process_noise >= 0)) throw std::invalid_argument("fit_clme: process_noise: expected >= 0 (rad^2/s^3)");
  const eval::ProstheticSide ps = eval::parse_prosthetic_side(side);
  const io::LoadedClme<double> base = io::load_clme<double>(template_path);
  std::vector<fit::ClmeTrialData> data;
  for (std::size_t i = 0; i < trials.size(); ++i) {
    if (subjects[i].empty()) throw std::invalid_argument("fit_clme: subject of trial " + std::to_string(i) + " is empty");
    const std::string name = names.empty() ? trials[i].source : names[i];
    for (auto& d : eval::clme_trial_data(trials[i], subjects[i], name, ps, velocity_cutoff_hz)) data.push_back(std::move(d));
  }
  eval::ClmeTrainingOptions o;
  o.process_noise = process_noise;
  o.cross_validate = cross_validate;
  ClmeTraining t;
  t.r = eval::train_clme(data, base.params, o);
  t.template_path = template_path;
  t.trials = trials.size();
  t.prosthetic_side = side;
  return t;
}

struct MlcmTraining {
  eval::MlcmTrainingResult r;
  std::string template_path;
  std::size_t groups = 0;
};

MlcmParams<double> mlcm_template(const std::string& path, py::handle hip_range_deg, py::handle knee_range_deg) {
  MlcmParams<double> p = io::load_mlcm<double>(path).params;
  if (!hip_range_deg.is_none()) {
    const auto r = hip_range_deg.cast<std::pair<double, double>>();
    p.mapping.hip_min = deg2rad(r.first);
    p.mapping.hip_max = deg2rad(r.second);
  }
  if (!knee_range_deg.is_none()) {
    const auto r = knee_range_deg.cast<std::pair<double, double>>();
    p.mapping.knee_min = deg2rad(r.first);
    p.mapping.knee_max = deg2rad(r.second);
  }
  return p;
}

py::dict lag_dict(const MlcmLagParams<double>& l) {
  return py::dict(py::arg("a0_s") = l.a0, py::arg("a1_s_per_m") = l.a1, py::arg("a1_s_per_kmh") = l.a1 / 3.6,
                  py::arg("a2") = l.a2);
}

}  // namespace

void bind_training(py::module_& m) {
  py::class_<ClmeTraining>(m, "ClmeTraining",
                           "The result of fit_clme: the fitted mapping, the Kalman noise, in-sample and "
                           "leave-one-subject-out scores (raw Eq. 1 and Kalman-filtered through the real-time step).")
      .def_property_readonly("K", [](const ClmeTraining& t) { return Eigen::MatrixXd(t.r.params.mapping.K); },
                             "Eq. 1 gain (SI): rows knee angle, velocity; columns sound hip, knee, their velocities")
      .def_property_readonly("k", [](const ClmeTraining& t) { return Eigen::VectorXd(t.r.params.mapping.k); },
                             "Eq. 1 offset (rad, rad/s)")
      .def_property_readonly("measurement_noise", [](const ClmeTraining& t) { return Eigen::MatrixXd(t.r.params.kalman[0].R); },
                             "Kalman R of the knee (residual covariance, SI)")
      .def_property_readonly("process_noise", [](const ClmeTraining& t) { return t.r.params.kalman[0].process_noise; },
                             "Kalman q (rad^2/s^3)")
      .def_property_readonly("samples", [](const ClmeTraining& t) { return t.r.fit.samples; })
      .def_property_readonly("subjects", [](const ClmeTraining& t) { return t.r.subjects; })
      .def_property_readonly("template", [](const ClmeTraining& t) { return t.template_path; })
      .def_property_readonly("in_sample",
                             [](const ClmeTraining& t) {
                               return py::dict(py::arg("raw") = scores_dict(t.r.in_sample_raw),
                                               py::arg("kalman") = scores_dict(t.r.in_sample_kalman),
                                               py::arg("trials") = trial_scores(t.r.in_sample_trials));
                             })
      .def_property_readonly("cross_validation",
                             [](const ClmeTraining& t) -> py::object {
                               if (!t.r.cross_validated) return py::none();
                               return py::dict(py::arg("scheme") = "leave-one-subject-out",
                                               py::arg("raw") = scores_dict(t.r.cv_raw),
                                               py::arg("kalman") = scores_dict(t.r.cv_kalman),
                                               py::arg("trials") = trial_scores(t.r.cv_trials));
                             })
      .def(
          "save",
          [](const ClmeTraining& t, const std::string& path, const std::string& name, const std::string& activity,
             const std::string& source, bool force) {
            io::check_output_free(path, force ? io::Overwrite::kReplace : io::Overwrite::kRefuse);
            io::ClmeFileMeta meta;
            meta.name = name;
            meta.source = source.empty() ? "tandem Python fit_clme (BLUE, Vallery et al. Eq. 2-6; R from the regression "
                                           "residuals) on " + std::to_string(t.trials) + " trials, prosthetic side " +
                                               t.prosthetic_side + "; untrained fields from " + t.template_path
                                         : source;
            meta.activity = activity;
            meta.hip_angle_def = io::HipAngleDef::kHipJoint;
            meta.inputs = {"sound_hip", "sound_knee"};
            meta.outputs = {"prosthetic_knee"};
            meta.unit = io::AngleUnit::kDeg;
            meta.prosthetic_side = eval::single_side(eval::parse_prosthetic_side(t.prosthetic_side));
            meta.write_prosthetic_side = true;
            eval::write_clme_params(path, t.r.params, meta);
          },
          py::arg("path"), py::arg("name") = "clme_fit", py::arg("activity") = "level", py::arg("source") = "",
          py::kw_only(), py::arg("force") = false,
          "Writes the parameter file (validated, re-read by load_clme in float and double, then renamed into place; "
          "nothing is written on error), as tandem fit clme --output; an existing file only with force=True.");
  m.def("_fit_phase", &fit_phase, py::arg("c3d"), py::arg("trials"), py::arg("subjects"), py::arg("template"),
        py::arg("prosthetic_side"), py::arg("hip_angle_def"), py::arg("markers"), py::arg("harmonics"),
        py::arg("no_load_cell"), py::arg("no_toe_off"), py::arg("cv"), py::arg("cv_by"), py::arg("output"),
        py::arg("force"), py::arg("name"), py::arg("data_source"), py::arg("data_root"));
  m.def("_fit_clme", &train_clme, py::arg("trials"), py::arg("subjects"), py::arg("names"), py::arg("prosthetic_side"),
        py::arg("template"), py::arg("process_noise"), py::arg("cross_validate"), py::arg("velocity_cutoff_hz"));

  py::class_<fit::MlcmGroup>(m, "MlcmGroup",
                             "One MLCM training group: one speed and stride mode, uniformly sampled from heel strike up "
                             "to (not including) the next.")
      .def(py::init([](double speed_ms, double period_s, const Eigen::VectorXd& hip, const Eigen::VectorXd& knee,
                       int cycles, const std::string& label) {
             fit::MlcmGroup g;
             g.speed_ms = speed_ms;
             g.period_s = period_s;
             g.hip_rad = hip;
             g.knee_rad = knee;
             g.cycles = cycles;
             g.label = label;
             return g;
           }),
           py::arg("speed_ms"), py::arg("period_s"), py::arg("hip_rad"), py::arg("knee_rad"), py::arg("cycles") = 1,
           py::arg("label") = "")
      .def_readwrite("speed_ms", &fit::MlcmGroup::speed_ms)
      .def_readwrite("period_s", &fit::MlcmGroup::period_s)
      .def_readwrite("hip_rad", &fit::MlcmGroup::hip_rad)
      .def_readwrite("knee_rad", &fit::MlcmGroup::knee_rad)
      .def_readwrite("cycles", &fit::MlcmGroup::cycles)
      .def_readwrite("label", &fit::MlcmGroup::label)
      .def("__repr__", [](const fit::MlcmGroup& g) {
        return "<MlcmGroup '" + g.label + "' v=" + std::to_string(g.speed_ms) + " m/s T=" + std::to_string(g.period_s) +
               " s, " + std::to_string(g.hip_rad.size()) + " samples>";
      });

  m.def(
      "mlcm_groups_from_markers",
      [](const fit::SagittalKinematics& k, const std::string& hip, int samples_per_cycle, double min_s, double max_s,
         bool require_toe_off, py::object rejected) {
        fit::MlcmStrideOptions o;
        if (hip == "thigh_inclination" || hip == "thigh")
          o.hip = io::Joint::kThigh;
        else if (hip == "hip_joint" || hip == "hip")
          o.hip = io::Joint::kHip;
        else
          throw std::invalid_argument("hip: expected thigh_inclination or hip_joint, got \"" + hip + "\"");
        o.samples_per_cycle = samples_per_cycle;
        o.limits.min_s = min_s;
        o.limits.max_s = max_s;
        o.limits.require_toe_off = require_toe_off;
        std::vector<std::string> rej;
        auto g = fit::mlcm_groups_from_strides(k, o, &rej);
        if (!rejected.is_none())
          for (const auto& r : rej) rejected.attr("append")(r);
        return g;
      },
      py::arg("kinematics"), py::arg("hip"), py::arg("samples_per_cycle") = 100, py::arg("min_s") = 0.4,
      py::arg("max_s") = 3.0, py::arg("require_toe_off") = true, py::arg("rejected") = py::none(),
      "One group per whole stride of either side of sagittal_from_markers() kinematics (as tandem fit mlcm --c3d); "
      "hip: thigh_inclination or hip_joint. Refused strides are described in `rejected` (a list).");
  m.def(
      "read_mlcm_groups",
      [](const std::string& path, const std::string& group, const std::string& phase, const std::string& hip_deg,
         const std::string& knee_deg, const std::string& speed, double speed_factor, const std::string& froude,
         double leg_length, const std::string& period, const std::vector<double>& period_table, double period_fixed,
         double hip_sign, double knee_sign) {
        io::MlcmGroupColumns c;
        c.group = group;
        c.phase = phase;
        c.hip_deg = hip_deg;
        c.knee_deg = knee_deg;
        c.speed = speed;
        c.speed_factor = speed_factor;
        c.froude = froude;
        c.leg_length = leg_length;
        c.period = period;
        c.period_table = period_table;
        c.period_fixed = period_fixed;
        c.hip_sign = hip_sign;
        c.knee_sign = knee_sign;
        return io::read_mlcm_groups(path, c);
      },
      py::arg("path"), py::kw_only(), py::arg("group"), py::arg("phase"), py::arg("hip_deg"), py::arg("knee_deg"),
      py::arg("speed") = "", py::arg("speed_factor") = 1.0, py::arg("froude") = "", py::arg("leg_length") = 0.0,
      py::arg("period") = "", py::arg("period_table") = std::vector<double>{}, py::arg("period_fixed") = 0.0,
      py::arg("hip_sign") = 1.0, py::arg("knee_sign") = 1.0,
      "MLCM groups from a long-format table (as tandem fit mlcm --input): every column named explicitly.");

  py::class_<MlcmTraining>(m, "MlcmTraining",
                           "The result of fit_mlcm: per-group lags and fits, Phi (Eq. 6, SI), Eq. 9's A0..A2.")
      .def_property_readonly("phi", [](const MlcmTraining& t) { return Eigen::VectorXd(t.r.fit.phi); },
                             "(B00 B10 B01 B11 B02 B12), B1m per m/s")
      .def_property_readonly("lag", [](const MlcmTraining& t) { return lag_dict(t.r.params.lag); },
                             "Eq. 9 in use: fitted, or the template's (see lag_from_template, notes)")
      .def_property_readonly("lag_fitted", [](const MlcmTraining& t) { return t.r.fit.lag_fitted; })
      .def_property_readonly("lag_from_template", [](const MlcmTraining& t) { return t.r.lag_from_template; })
      .def_property_readonly("rmse_deg", [](const MlcmTraining& t) { return t.r.fit.rmse_deg; },
                             "knee RMSE of the mapping over every group")
      .def_property_readonly("lag_rmse_s", [](const MlcmTraining& t) { return t.r.fit.lag_rmse_s; })
      .def_property_readonly("notes", [](const MlcmTraining& t) { return t.r.notes; })
      .def_property_readonly("template", [](const MlcmTraining& t) { return t.template_path; })
      .def_property_readonly(
          "groups",
          [](const MlcmTraining& t) {
            py::list out;
            for (const auto& g : t.r.fit.groups)
              out.append(py::dict(py::arg("label") = g.label, py::arg("speed_ms") = g.speed_ms,
                                  py::arg("period_s") = g.period_s, py::arg("samples") = g.samples,
                                  py::arg("lag_s") = g.search.lag_s, py::arg("lag_samples") = g.search.lag_samples,
                                  py::arg("correlation") = g.search.correlation,
                                  py::arg("correlation_phi") = g.correlation_phi, py::arg("rmse_deg") = g.rmse_deg,
                                  py::arg("lag_eq9_s") = g.lag_model_s,
                                  py::arg("correlation_curve") = g.search.correlation_curve));
            return out;
          },
          "per group: the lag search (Fig. 4) and the global mapping's fit")
      .def(
          "save",
          [](const MlcmTraining& t, const std::string& path, const std::string& hip_angle_def, const std::string& name,
             const std::string& source, bool force) {
            io::check_output_free(path, force ? io::Overwrite::kReplace : io::Overwrite::kRefuse);
            const std::string src = source.empty() ? "tandem Python fit_mlcm on " + std::to_string(t.groups) +
                                                         " groups (Eq. 9 " +
                                                         (t.r.lag_from_template ? "from the template" : "fitted") +
                                                         "); untrained fields from " + t.template_path
                                                   : source;
            io::save_mlcm(path, t.r.params, t.template_path, name, src, hip_angle_def);
          },
          py::arg("path"), py::arg("hip_angle_def"), py::arg("name") = "mlcm_fit", py::arg("source") = "",
          py::kw_only(), py::arg("force") = false,
          "Writes the parameter file (every untrained field from the template, validated, atomic), as tandem fit "
          "mlcm --output (an existing file only with force=True); hip_angle_def: hip_joint or thigh_inclination (what the "
          "training hip angle was).");
  m.def(
      "_fit_mlcm",
      [](const std::vector<fit::MlcmGroup>& groups, const std::string& template_path, int lag_subdivisions,
         bool fit_lag_model, bool lag_fallback_to_template, py::object hip_range_deg, py::object knee_range_deg) {
        eval::MlcmTrainingOptions o;
        o.lag_subdivisions = lag_subdivisions;
        o.fit_lag_model = fit_lag_model;
        o.lag_fallback_to_template = lag_fallback_to_template;
        o.hip_range_from_data = hip_range_deg.is_none();
        MlcmTraining t;
        t.r = eval::train_mlcm(groups, mlcm_template(template_path, hip_range_deg, knee_range_deg), o);
        t.template_path = template_path;
        t.groups = groups.size();
        return t;
      },
      py::arg("groups"), py::arg("template"), py::arg("lag_subdivisions"), py::arg("fit_lag_model"),
      py::arg("lag_fallback_to_template"), py::arg("hip_range_deg"), py::arg("knee_range_deg"));
  m.def(
      "_cross_validate_mlcm",
      [](const std::vector<fit::MlcmGroup>& groups, const std::string& template_path, py::object fold_keys,
         int lag_subdivisions, bool fit_lag_model, py::object hip_range_deg, py::object knee_range_deg) {
        const MlcmParams<double> base = mlcm_template(template_path, hip_range_deg, knee_range_deg);
        fit::MlcmFitOptions fo;
        fo.lag_subdivisions = lag_subdivisions;
        fo.fit_lag_model = fit_lag_model;
        fo.lag_template = base.lag;
        std::vector<std::string> keys;
        if (!fold_keys.is_none()) keys = fold_keys.cast<std::vector<std::string>>();
        const fit::MlcmCvResult r =
            fit::cross_validate_mlcm(groups, eval::mlcm_ranges(base), fo, fold_keys.is_none() ? nullptr : &keys);
        py::list gs;
        for (const auto& g : r.groups)
          gs.append(py::dict(py::arg("label") = g.label, py::arg("speed_ms") = g.speed_ms, py::arg("period_s") = g.period_s,
                             py::arg("lag_s") = g.lag_s, py::arg("rmse_deg") = g.rmse_deg,
                             py::arg("correlation") = g.correlation, py::arg("phi") = Eigen::VectorXd(g.phi),
                             py::arg("predicted_knee_rad") = g.predicted_knee_rad));
        return py::dict(py::arg("groups") = gs, py::arg("rmse_deg") = r.rmse_deg,
                        py::arg("rmse_deg_interior") = r.rmse_deg_interior);
      },
      py::arg("groups"), py::arg("template"), py::arg("fold_keys"), py::arg("lag_subdivisions"),
      py::arg("fit_lag_model"), py::arg("hip_range_deg"), py::arg("knee_range_deg"));
}

}  // namespace tandem::python
