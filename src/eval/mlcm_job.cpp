#include "tandem/eval/mlcm_job.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <utility>

#include "tandem/core/types.hpp"
#include "tandem/fit/mlcm_strides.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/files.hpp"
#include "tandem/io/input_names.hpp"
#include "tandem/io/markers.hpp"
#include "tandem/io/mlcm_groups.hpp"
#include "tandem/io/params_mlcm.hpp"

namespace tandem::eval {

namespace {

bool finite_pair(const std::vector<double>& v) {
  return v.empty() || (v.size() == 2 && std::isfinite(v[0]) && std::isfinite(v[1]));
}

// The options the command line checks with its parser, and those it checks together, in the order
// the program reports them.
void check_options(const MlcmFitJob& job) {
  if (job.cv_by != "group" && job.cv_by != "file" && job.cv_by != "subject")
    throw io::OptionError("fit mlcm: --cv-by: expected group, file or subject, got \"" + job.cv_by + "\"");
  if (!job.hip_angle_def.empty() && job.hip_angle_def != "hip_joint" && job.hip_angle_def != "thigh_inclination")
    throw io::OptionError("fit mlcm: --hip-angle-def: expected hip_joint or thigh_inclination, got \"" +
                          job.hip_angle_def + "\"");
  if (job.speed_unit != "m/s" && job.speed_unit != "km/h")
    throw io::OptionError("--speed-unit: expected m/s or km/h, got " + job.speed_unit);
  if (job.lag_subdivisions < 1 || job.lag_subdivisions > 100)
    throw io::OptionError("fit mlcm: --lag-subdivisions: expected 1..100, got " + std::to_string(job.lag_subdivisions));
  if (job.samples_per_stride < 10 || job.samples_per_stride > 10000)
    throw io::OptionError("fit mlcm: --samples-per-stride: expected 10..10000, got " +
                          std::to_string(job.samples_per_stride));
  if (!finite_pair(job.hip_range_deg)) throw io::OptionError("fit mlcm: --hip-range: expected MIN,MAX deg");
  if (!finite_pair(job.knee_range_deg)) throw io::OptionError("fit mlcm: --knee-range: expected MIN,MAX deg");
  // together (the program's parser checks none of these)
  if (job.cv_by != "group" && job.c3d.empty()) throw io::OptionError("fit mlcm: --cv-by file|subject needs --c3d");
  if (job.c3d.empty() && (!job.leg_markers.empty() || !job.side_prefixes.empty() || !job.pelvis_markers.empty()))
    throw io::OptionError("fit mlcm: --leg-markers, --side-prefixes and --pelvis-markers belong to --c3d");
  if (job.input.empty() == job.c3d.empty()) throw io::OptionError("fit mlcm: give --input (a CSV) or --c3d (trials)");
  if (!job.c3d.empty()) {
    if (job.hip_angle_def.empty())
      throw io::OptionError("fit mlcm: --c3d needs --hip-angle-def: thigh_inclination or hip_joint (which "
                            "marker angle is the MLCM hip input)");
    if (!job.group_column.empty() || !job.speed_column.empty() || !job.froude_column.empty() ||
        !job.period_column.empty() || !job.period_table.empty() || job.period > 0 || !job.phase_column.empty() ||
        !job.hip_column.empty() || !job.knee_column.empty() || job.negate_hip || job.negate_knee)
      throw io::OptionError("fit mlcm: the column, period and sign options belong to --input, not --c3d "
                            "(speed and period come from the markers and events)");
    return;
  }
  if (job.group_column.empty() || job.phase_column.empty() || job.hip_column.empty() || job.knee_column.empty())
    throw io::OptionError("fit mlcm: --input needs --group-column, --phase-column, --hip-column and --knee-column");
  if (job.speed_column.empty() == job.froude_column.empty())
    throw io::OptionError("fit mlcm: give --speed-column or --froude-column");
  if (!job.froude_column.empty() && !(job.leg_length > 0))
    throw io::OptionError("fit mlcm: --froude-column needs --leg-length");
  if (job.period_column.empty() && job.period_table.empty() && !(job.period > 0))
    throw io::OptionError("fit mlcm: give --period-column, --period-table or --period");
  if (!job.output.empty() && job.hip_angle_def.empty())
    throw io::OptionError("fit mlcm: --output needs --hip-angle-def (hip_joint or thigh_inclination)");
}

std::vector<fit::MlcmGroup> read_groups_from_table(const MlcmFitJob& job, const std::string& input) {
  io::MlcmGroupColumns c;
  c.group = job.group_column;
  c.speed = job.speed_column;
  c.froude = job.froude_column;
  c.speed_factor = job.speed_unit == "km/h" ? 1 / 3.6 : 1;
  c.leg_length = job.leg_length;
  c.period = job.period_column;
  c.period_table = job.period_table;
  c.period_fixed = job.period;
  c.phase = job.phase_column;
  c.hip_deg = job.hip_column;
  c.knee_deg = job.knee_column;
  c.hip_sign = job.negate_hip ? -1 : 1;
  c.knee_sign = job.negate_knee ? -1 : 1;
  return io::read_mlcm_groups(input, c);
}

}  // namespace

std::string MlcmFitJob::resolve(const std::string& spec) const { return io::resolve_option_input(spec, data_root); }

nlohmann::json MlcmFitJobResult::to_json() const {
  const double r2d = 180.0 / kPi<double>;
  const fit::MlcmFitResult& r = trained.fit;
  nlohmann::json j;
  j["input"] = input;
  j["c3d"] = c3d;
  j["notes"] = notes;
  j["template"] = template_file;
  j["output"] = output.empty() ? nlohmann::json(nullptr) : nlohmann::json(output);
  j["lag_subdivisions"] = lag_subdivisions;
  j["ranges_deg"] = {{"hip", {ranges.hip_min * r2d, ranges.hip_max * r2d}},
                     {"knee", {ranges.knee_min * r2d, ranges.knee_max * r2d}}};
  for (const auto& g : r.groups)
    j["groups"].push_back({{"label", g.label},
                           {"speed_ms", g.speed_ms},
                           {"period_s", g.period_s},
                           {"samples", g.samples},
                           {"lag_s", g.search.lag_s},
                           {"lag_samples", g.search.lag_samples},
                           {"lag_percent", 100 * g.search.lag_s / g.period_s},
                           {"correlation", g.search.correlation},
                           {"correlation_phi", g.correlation_phi},
                           {"rmse_deg", g.rmse_deg},
                           {"lag_eq9_s", g.lag_model_s}});
  j["phi_si"] = {r.phi(0), r.phi(1), r.phi(2), r.phi(3), r.phi(4), r.phi(5)};
  j["phi_kmh"] = {r.phi(0), r.phi(1) / 3.6, r.phi(2), r.phi(3) / 3.6, r.phi(4), r.phi(5) / 3.6};
  j["lag_model"] = {{"fitted", r.lag_fitted}, {"A0_s", r.lag.a0}, {"A1_s_per_m", r.lag.a1},
                    {"A1_per_kmh", r.lag.a1 / 3.6}, {"A2", r.lag.a2}, {"rmse_s", r.lag_rmse_s},
                    {"used", trained.lag_from_template ? "template" : "fitted"}};
  j["speed_range_ms"] = {trained.params.gait.speed_min, trained.params.gait.speed_max};
  j["hip_range_deg"] = {rad2deg(trained.params.mapping.hip_min), rad2deg(trained.params.mapping.hip_max)};
  j["leg_length_m"] = trained.params.gait.leg_length;
  j["rmse_deg"] = r.rmse_deg;
  if (cross_validated) {
    const fit::MlcmCvResult& cv = cross_validation;
    nlohmann::json jc;
    for (const auto& g : cv.groups)
      jc["groups"].push_back({{"label", g.label},
                              {"speed_ms", g.speed_ms},
                              {"period_s", g.period_s},
                              {"lag_eq9_s", g.lag_s},
                              {"rmse_deg", g.rmse_deg},
                              {"correlation", g.correlation}});
    jc["rmse_deg"] = cv.rmse_deg;
    jc["rmse_deg_interior"] = cv.rmse_deg_interior;
    jc["scheme"] = "leave-one-" + cv_by + "-out; held-out knee = training Phi on the hip lagged by the training Eq. 9";
    j["cross_validation"] = jc;
  }
  j["seconds"] = seconds;
  return j;
}

MlcmFitJobResult run_mlcm_fit_job(const MlcmFitJob& job) {
  const auto t0 = std::chrono::steady_clock::now();
  check_options(job);
  MlcmFitJobResult res;
  res.c3d = job.c3d;
  res.template_file = job.template_file;
  res.output = job.output;
  res.cv_by = job.cv_by;
  res.hip_angle_def = job.hip_angle_def;
  res.lag_subdivisions = job.lag_subdivisions;
  res.no_lag_model = job.no_lag_model;
  res.hip_range_given = !job.hip_range_deg.empty();
  res.input = job.input;

  const std::string tmpl = job.resolve(job.template_file);
  const std::string input = job.resolve(job.input);
  std::vector<std::string> c3d;
  for (const std::string& f : job.c3d) c3d.push_back(job.resolve(f));
  // the output: never one of the inputs, never an existing file unless force; checked before the fit
  if (!job.output.empty()) {
    std::vector<std::pair<std::string, std::string>> inputs{{"--template", tmpl}, {"--input", input}};
    for (const std::string& f : c3d) inputs.emplace_back("--c3d", f);
    io::refuse_output_is_input("--output", job.output, inputs);
    io::check_output_free(job.output, job.force ? io::Overwrite::kReplace : io::Overwrite::kRefuse);
  }
  std::string provenance_text = io::provenance("template", tmpl);
  if (!job.input.empty()) provenance_text += "; " + io::provenance("input", input);
  for (const std::string& f : c3d) provenance_text += "; " + io::provenance("c3d", f);

  std::vector<fit::MlcmGroup> groups;
  std::vector<std::string> fold_keys;  // cv_by: the fold of each group
  if (!job.c3d.empty()) {
    // Whole strides from marker trajectories (io/markers.hpp): one group per stride and side.
    fit::MlcmStrideOptions so;
    so.hip = job.hip_angle_def == "hip_joint" ? io::Joint::kHip : io::Joint::kThigh;
    so.samples_per_cycle = job.samples_per_stride;
    const io::SagittalMarkerSet ms = sagittal_marker_set(job.leg_markers, job.side_prefixes, job.pelvis_markers, job.max_marker_gap_s);
    for (const std::string& file : c3d) {
      const io::C3dFile c3d_file = io::read_c3d(file);
      const fit::SagittalKinematics k = io::sagittal_from_markers(c3d_file, ms);
      for (std::string& n : io::marker_reading_notes(k, file)) res.notes.push_back(std::move(n));
      std::vector<std::string> rejected;
      std::vector<fit::MlcmGroup> g = fit::mlcm_groups_from_strides(k, so, &rejected);
      for (auto& r : rejected) res.notes.push_back(file + ": " + r);
      const std::string stem = std::filesystem::path(file).stem().string();
      for (const auto& x : g)
        fold_keys.push_back(job.cv_by == "file" ? stem : job.cv_by == "subject" ? stem.substr(0, stem.find('_')) : x.label);
      groups.insert(groups.end(), std::make_move_iterator(g.begin()), std::make_move_iterator(g.end()));
    }
    res.input = std::to_string(job.c3d.size()) + " C3D file(s) (marker strides, " + job.hip_angle_def + ")";
  } else {
    groups = read_groups_from_table(job, input);
  }
  res.groups = groups.size();

  io::LoadedMlcm<double> base = io::load_mlcm<double>(tmpl);
  if (!job.hip_range_deg.empty()) {
    base.params.mapping.hip_min = deg2rad(job.hip_range_deg.at(0));
    base.params.mapping.hip_max = deg2rad(job.hip_range_deg.at(1));
  }
  if (!job.knee_range_deg.empty()) {
    base.params.mapping.knee_min = deg2rad(job.knee_range_deg.at(0));
    base.params.mapping.knee_max = deg2rad(job.knee_range_deg.at(1));
  }
  res.template_params = base.params;
  // The same training as `tandem eval` (train_mlcm): a fitted Eq. 9 that is no valid parameter set
  // (a lag <= 0 somewhere in the speed and period ranges) is replaced by the template's A0..A2, and
  // the notes say so.
  MlcmTrainingOptions mo;
  mo.lag_subdivisions = job.lag_subdivisions;
  mo.fit_lag_model = !job.no_lag_model;
  mo.lag_fallback_to_template = true;
  mo.hip_range_from_data = job.hip_range_deg.empty();
  if (job.progress) mo.progress = [&job](std::size_t d, std::size_t n) { job.progress("lag search", d, n); };
  res.trained = train_mlcm(groups, base.params, mo);
  res.notes.insert(res.notes.end(), res.trained.notes.begin(), res.trained.notes.end());
  res.ranges = mlcm_ranges(res.trained.params);
  res.cross_validated = job.cv;
  if (job.cv) {
    fit::MlcmFitOptions fo;
    fo.lag_subdivisions = job.lag_subdivisions;
    fo.fit_lag_model = !job.no_lag_model;
    fo.lag_template = base.params.lag;
    if (job.progress) fo.progress = [&job](std::size_t d, std::size_t n) { job.progress("leave-one-group-out", d, n); };
    res.cross_validation = fit::cross_validate_mlcm(groups, res.ranges, fo, job.cv_by == "group" ? nullptr : &fold_keys);
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  res.source = "tandem fit mlcm on " + res.input + " (" + std::to_string(groups.size()) + " groups; lag search at dt/" +
               std::to_string(job.lag_subdivisions) + "; Eq. 9 " +
               (res.trained.lag_from_template ? "from the template" : "fitted") +
               "); speed range from the training speeds; untrained fields from the template; files: " + provenance_text;
  if (!job.output.empty()) io::save_mlcm(job.output, res.trained.params, tmpl, job.name, res.source, job.hip_angle_def);
  return res;
}

}  // namespace tandem::eval
