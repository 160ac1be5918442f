// `tandem demo`: the main job on bundled data. Until the closed-loop simulation lands it
//  1. loads the paper's CLME level-walking preset and runs it over the bundled recorded gait (BTK
//     Plug-in-Gait trials, each leg in turn as the "sound" side, the other knee as ground truth);
//  2. fits CLME on one bundled trial and runs it on the other (leave-one-trial-out),
// and prints the knee estimate's error (raw regression of Eq. 1 and Kalman-filtered).
#include <cstdio>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "tandem/eval/offline.hpp"
#include "tandem/fit/clme_fit.hpp"
#include "tandem/fit/signal.hpp"
#include "tandem/io/params.hpp"

namespace tandem::app {
namespace {

struct DemoOptions {
  std::string params = "params/clme/vallery2009_level.json";
  std::vector<std::string> trials = {"data/btk_plugingait/PiG_Motion3_FF_angles.csv",
                                     "data/btk_plugingait/PiG_Motion-FlatFoot-Full_angles.csv"};
  bool json = false;
};

struct Errors {
  double raw_deg, kf_deg, kf_degps;
  int faulty;
};

Errors evaluate(const ClmeParams<double>& p, const eval::SagittalTrial& t) {
  const eval::ClmeOfflineResult r = eval::run_clme_offline(p, t.t, t.H);
  const double r2d = 180.0 / kPi<double>;
  return {fit::rmse(r.raw.col(0), t.P.col(0)) * r2d, fit::rmse(r.filtered.col(0), t.P.col(0)) * r2d,
          fit::rmse(r.filtered.col(1), t.P.col(1)) * r2d, static_cast<int>((r.faults.array() != 0).count())};
}

int run_demo(const DemoOptions& o) {
  const io::LoadedClme<double> loaded = io::load_clme<double>(resource_path(o.params));
  std::vector<std::vector<eval::SagittalTrial>> per_file;
  for (const std::string& rel : o.trials)
    per_file.push_back({eval::sagittal_trial_from_csv(resource_path(rel), "l"),
                        eval::sagittal_trial_from_csv(resource_path(rel), "r")});

  nlohmann::json out;
  out["params"] = {{"path", o.params}, {"name", loaded.info.name}, {"hash", loaded.info.hash}};
  auto row = [&](const char* section, const eval::SagittalTrial& t, const Errors& e) {
    out[section].push_back({{"trial", t.name}, {"samples", t.t.size()}, {"rmse_raw_deg", e.raw_deg},
                            {"rmse_kf_deg", e.kf_deg}, {"rmse_kf_velocity_degps", e.kf_degps},
                            {"samples_with_faults", e.faulty}});
    if (!o.json)
      std::printf("  %-42s %7ld %10.2f %10.2f %12.1f %8d\n", t.name.c_str(), static_cast<long>(t.t.size()), e.raw_deg,
                  e.kf_deg, e.kf_degps, e.faulty);
  };
  auto header = [] {
    std::printf("  %-42s %7s %10s %10s %12s %8s\n", "trial (sound->estimated)", "samples", "raw deg", "KF deg", "KF deg/s",
                "faulty");
  };
  if (!o.json) {
    std::printf("tandem demo: CLME on bundled recorded gait (sound hip + knee in, other knee estimated)\n\n");
    std::printf("1. Paper preset '%s' (%s, hash %s)\n", loaded.info.name.c_str(), o.params.c_str(), loaded.info.hash.c_str());
    header();
  }
  for (const auto& f : per_file)
    for (const auto& t : f) row("paper_preset", t, evaluate(loaded.params, t));

  if (!o.json) {
    std::printf("\n2. CLME fitted (BLUE, Eq. 2-6) on the other bundled trial, both legs; Kalman noise from its residuals\n");
    header();
  }
  for (std::size_t i = 0; i < per_file.size() && per_file.size() > 1; ++i) {
    std::vector<eval::SagittalTrial> train;
    for (std::size_t j = 0; j < per_file.size(); ++j)
      if (j != i) train.insert(train.end(), per_file[j].begin(), per_file[j].end());
    Eigen::MatrixXd H, P;
    eval::stack_trials(train, H, P);
    const fit::ClmeFitResult f = fit::fit_clme(H, P, 2, 2, 1, 2);
    ClmeParams<double> p = loaded.params;  // same filter settings, limits and controller as the preset
    p.mapping.K = f.mapping.K;
    p.mapping.k = f.mapping.k;
    p.kalman[0].R = f.residual_cov[0];
    const Status st = p.configure();
    if (!st.ok()) throw std::runtime_error(std::string("fitted CLME: ") + st.error);
    for (const auto& t : per_file[i]) row("leave_one_trial_out", t, evaluate(p, t));
  }
  if (o.json) {
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    std::printf("\nThe preset was fitted to another subject and other sensors (goniometers, 3 km/h): its velocity\n"
                "offset k2 = -573.82 deg/s presumes that subject's mean hip and knee angles, so on this data the\n"
                "regressed velocity is biased and the Kalman filter, which integrates it, drifts. A mapping\n"
                "fitted to comparable data (section 2) shows what the method does: the filter improves the angle.\n");
  }
  return 0;
}

const RegisterCommand reg("demo", [](CLI::App& app) -> std::function<int()> {
  auto opts = std::make_shared<DemoOptions>();
  CLI::App* sub = app.add_subcommand("demo", "Run the main job on bundled data (no hardware needed)");
  sub->add_option("--params", opts->params, "CLME parameter file")->capture_default_str();
  sub->add_option("--trial", opts->trials, "Angle CSV trial(s): time_s, hip/knee_flexion_{l,r}_deg");
  sub->add_flag("--json", opts->json, "Machine-readable output");
  return [opts] { return run_demo(*opts); };
});

}  // namespace
}  // namespace tandem::app
