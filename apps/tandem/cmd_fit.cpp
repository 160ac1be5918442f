// `tandem fit <method>`: training of a coordination mapping from recorded gait, writing a parameter
// file and a report. Methods: `mlcm` (paper 2, docs/training.md).
//
// Adding a method (e.g. `clme`): write a `FitMethod setup_<method>(CLI::App& fit)` that adds its
// sub-subcommand to `fit` and returns the action, and list it in kFitMethods below.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <unistd.h>

#include "command.hpp"
#include "tandem/fit/mlcm_fit.hpp"
#include "tandem/io/mlcm_groups.hpp"
#include "tandem/io/params_mlcm.hpp"

namespace tandem::app {
namespace {

using FitAction = std::function<int()>;
using FitMethod = FitAction (*)(CLI::App& fit);

/// A progress bar on stderr, shown only once an operation has taken more than a second and only on
/// a terminal (so --json output and logs stay clean).
class Progress {
 public:
  explicit Progress(std::string what) : what_(std::move(what)), t0_(std::chrono::steady_clock::now()) {}
  void operator()(std::size_t done, std::size_t total) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    if (s < 1.0 || !isatty(STDERR_FILENO)) return;
    const int width = 30, fill = static_cast<int>(width * static_cast<double>(done) / static_cast<double>(total));
    std::fprintf(stderr, "\r%s [%s%s] %zu/%zu", what_.c_str(), std::string(static_cast<std::size_t>(fill), '#').c_str(),
                 std::string(static_cast<std::size_t>(width - fill), '.').c_str(), done, total);
    shown_ = true;
    if (done == total) std::fprintf(stderr, "\n");
  }
  ~Progress() {
    if (shown_) std::fflush(stderr);
  }

 private:
  std::string what_;
  std::chrono::steady_clock::time_point t0_;
  bool shown_ = false;
};

// ---- fit mlcm ---------------------------------------------------------------------------------

struct MlcmOptions {
  std::string input;
  std::string group_col, speed_col, froude_col, period_col, phase_col, hip_col, knee_col;
  std::string speed_unit = "m/s";
  double leg_length = 0;
  std::vector<double> period_table;
  double period = 0;
  bool negate_hip = false, negate_knee = false;
  std::vector<double> hip_range, knee_range;  // deg
  std::string tmpl = "params/mlcm/lv2024_subject1.json";
  std::string output;
  std::string name = "mlcm_fit";
  std::string hip_angle_def;
  int lag_subdivisions = 1;
  bool no_lag_model = false;
  bool json = false;
};

int run_fit_mlcm(const MlcmOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  io::MlcmGroupColumns c;
  c.group = o.group_col;
  c.speed = o.speed_col;
  c.froude = o.froude_col;
  if (o.speed_unit == "m/s")
    c.speed_factor = 1;
  else if (o.speed_unit == "km/h")
    c.speed_factor = 1 / 3.6;
  else
    throw std::invalid_argument("--speed-unit: expected m/s or km/h, got " + o.speed_unit);
  c.leg_length = o.leg_length;
  c.period = o.period_col;
  c.period_table = o.period_table;
  c.period_fixed = o.period;
  c.phase = o.phase_col;
  c.hip_deg = o.hip_col;
  c.knee_deg = o.knee_col;
  c.hip_sign = o.negate_hip ? -1 : 1;
  c.knee_sign = o.negate_knee ? -1 : 1;
  const std::vector<fit::MlcmGroup> groups = io::read_mlcm_groups(o.input, c);

  const std::string tmpl = resource_path(o.tmpl);
  const io::LoadedMlcm<double> base = io::load_mlcm<double>(tmpl);
  fit::MlcmRanges ranges{base.params.mapping.hip_min, base.params.mapping.hip_max, base.params.mapping.knee_min,
                         base.params.mapping.knee_max};
  if (!o.hip_range.empty()) {
    ranges.hip_min = deg2rad(o.hip_range.at(0));
    ranges.hip_max = deg2rad(o.hip_range.at(1));
  }
  if (!o.knee_range.empty()) {
    ranges.knee_min = deg2rad(o.knee_range.at(0));
    ranges.knee_max = deg2rad(o.knee_range.at(1));
  }
  fit::MlcmFitOptions fo;
  fo.lag_subdivisions = o.lag_subdivisions;
  fo.fit_lag_model = !o.no_lag_model;
  fo.lag_template = base.params.lag;
  Progress bar("lag search");
  fo.progress = [&bar](std::size_t d, std::size_t n) { bar(d, n); };
  const fit::MlcmFitResult r = fit::fit_mlcm(groups, ranges, fo);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::string source = "tandem fit mlcm on " + o.input + " (" + std::to_string(groups.size()) +
                       " groups; lag search at dt/" + std::to_string(o.lag_subdivisions) + "; Eq. 9 " +
                       (r.lag_fitted ? "fitted" : "from the template") + "); untrained fields from " + o.tmpl;
  if (!o.output.empty()) io::save_mlcm(o.output, r.mapping, r.lag, tmpl, o.name, source, o.hip_angle_def);

  const double r2d = 180.0 / kPi<double>;
  if (o.json) {
    nlohmann::json j;
    j["input"] = o.input;
    j["template"] = o.tmpl;
    j["output"] = o.output.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.output);
    j["lag_subdivisions"] = o.lag_subdivisions;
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
                      {"A1_per_kmh", r.lag.a1 / 3.6}, {"A2", r.lag.a2}, {"rmse_s", r.lag_rmse_s}};
    j["rmse_deg"] = r.rmse_deg;
    j["seconds"] = seconds;
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("tandem fit mlcm: %zu groups from %s (lag search at dt/%d)\n\n", groups.size(), o.input.c_str(),
              o.lag_subdivisions);
  std::printf("  %-10s %7s %7s %6s %8s %6s %9s %8s %8s %9s\n", "group", "v m/s", "v km/h", "T s", "lag s", "lag %",
              "Eq.9 s", "r", "r(Phi)", "RMSE deg");
  for (const auto& g : r.groups)
    std::printf("  %-10s %7.3f %7.2f %6.3f %8.4f %6.1f %9.4f %8.4f %8.4f %9.2f\n", g.label.c_str(), g.speed_ms,
                g.speed_ms * 3.6, g.period_s, g.search.lag_s, 100 * g.search.lag_s / g.period_s, g.lag_model_s,
                g.search.correlation, g.correlation_phi, g.rmse_deg);
  std::printf("\n  Phi (B00 B10 B01 B11 B02 B12), B1m per km/h: %.4f %.4f %.4f %.4f %.4f %.4f\n", r.phi(0), r.phi(1) / 3.6,
              r.phi(2), r.phi(3) / 3.6, r.phi(4), r.phi(5) / 3.6);
  std::printf("  Eq. 9 (%s): A0 = %.4f s, A1 = %.4f per km/h (%.4f s/m), A2 = %.4f; RMSE vs searched lags %.4f s\n",
              r.lag_fitted ? "fitted" : "template, not fitted", r.lag.a0, r.lag.a1 / 3.6, r.lag.a1, r.lag.a2,
              r.lag_rmse_s);
  std::printf("  knee RMSE of the mapping over all groups: %.2f deg; %.3f s\n", r.rmse_deg, seconds);
  if (!o.output.empty()) std::printf("  wrote %s\n", o.output.c_str());
  return 0;
}

FitAction setup_mlcm(CLI::App& fit) {
  auto o = std::make_shared<MlcmOptions>();
  CLI::App* s = fit.add_subcommand(
      "mlcm", "Fit MLCM (Lv et al. 2024, Eq. 1-9): per-group motion lag, Phi, and A0..A2 of Eq. 9, from a long-format "
              "CSV with one gait cycle per group (docs/training.md)");
  s->add_option("--input", o->input, "Long-format CSV: one row per sample")->required()->check(CLI::ExistingFile);
  s->add_option("--group-column", o->group_col, "Numeric column identifying a group (speed x stride mode)")->required();
  auto* sp = s->add_option("--speed-column", o->speed_col, "Walking-speed column (unit: --speed-unit)");
  auto* fr = s->add_option("--froude-column", o->froude_col, "Froude-number column: v = Fr sqrt(g l_leg)");
  sp->excludes(fr);
  s->add_option("--speed-unit", o->speed_unit, "Unit of --speed-column: m/s or km/h")
      ->check(CLI::IsMember({"m/s", "km/h"}))
      ->capture_default_str();
  s->add_option("--leg-length", o->leg_length, "Leg length for --froude-column, m")->check(CLI::PositiveNumber);
  auto* pc = s->add_option("--period-column", o->period_col, "Gait-period column, s");
  auto* pt = s->add_option("--period-table", o->period_table,
                           "Gait periods, s, one per group in ascending order of the group value (comma separated)")
                 ->delimiter(',');
  auto* pf = s->add_option("--period", o->period, "One gait period for every group, s")->check(CLI::PositiveNumber);
  pc->excludes(pt)->excludes(pf);
  pt->excludes(pf);
  s->add_option("--phase-column", o->phase_col, "Cycle-phase column, percent 0..100 (uniform; 100 % repeats 0 %)")
      ->required();
  s->add_option("--hip-column", o->hip_col, "Hip angle column, deg")->required();
  s->add_option("--knee-column", o->knee_col, "Knee angle column, deg")->required();
  s->add_flag("--negate-hip", o->negate_hip, "Negate the hip column (to make flexion positive)");
  s->add_flag("--negate-knee", o->negate_knee, "Negate the knee column (e.g. OpenSim knee_angle)");
  s->add_option("--hip-range", o->hip_range, "Eq. 2 normalisation range MIN,MAX deg (default: the template's)")
      ->expected(2)
      ->delimiter(',');
  s->add_option("--knee-range", o->knee_range, "Eq. 3 normalisation range MIN,MAX deg (default: the template's)")
      ->expected(2)
      ->delimiter(',');
  s->add_option("--template", o->tmpl, "MLCM parameter file giving every untrained field (gains, limits, units)")
      ->capture_default_str();
  s->add_option("--output", o->output, "Parameter file to write (atomically; nothing is written on error)");
  s->add_option("--hip-angle-def", o->hip_angle_def,
                "What the hip column is: hip_joint (motion capture) or thigh_inclination (thigh IMU, the paper); "
                "written to the file (required with --output)")
      ->check(CLI::IsMember({"hip_joint", "thigh_inclination"}));
  s->add_option("--name", o->name, "\"name\" of the written parameter file")->capture_default_str();
  s->add_option("--lag-subdivisions", o->lag_subdivisions,
                "Candidate lags per sample interval (1 = every sample; k = steps of dt/k, interpolated)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  s->add_flag("--no-lag-model", o->no_lag_model, "Do not fit Eq. 9; keep the template's A0, A1, A2");
  s->add_flag("--json", o->json, "Machine-readable output");
  return [o, s]() -> int {
    if (!s->parsed()) return -1;
    if (o->speed_col.empty() == o->froude_col.empty())
      throw std::invalid_argument("fit mlcm: give --speed-column or --froude-column");
    if (!o->froude_col.empty() && !(o->leg_length > 0))
      throw std::invalid_argument("fit mlcm: --froude-column needs --leg-length");
    if (o->period_col.empty() && o->period_table.empty() && !(o->period > 0))
      throw std::invalid_argument("fit mlcm: give --period-column, --period-table or --period");
    if (!o->output.empty() && o->hip_angle_def.empty())
      throw std::invalid_argument("fit mlcm: --output needs --hip-angle-def (hip_joint or thigh_inclination)");
    return run_fit_mlcm(*o);
  };
}

// ---- fit ---------------------------------------------------------------------------------------

constexpr FitMethod kFitMethods[] = {&setup_mlcm};

const RegisterCommand reg("fit", [](CLI::App& app) -> std::function<int()> {
  CLI::App* fit = app.add_subcommand("fit", "Train a coordination mapping from recorded gait and write a parameter file");
  fit->require_subcommand(1);
  auto actions = std::make_shared<std::vector<FitAction>>();
  for (FitMethod m : kFitMethods) actions->push_back(m(*fit));
  return [actions]() -> int {
    for (const FitAction& a : *actions) {
      const int rc = a();
      if (rc >= 0) return rc;
    }
    return 1;
  };
});

}  // namespace
}  // namespace tandem::app
