// `tandem demo`: the main job on bundled data. Until the closed-loop simulation lands it loads the
// paper's CLME level-walking preset and runs it over bundled recorded gait (BTK Plug-in-Gait trials:
// left hip and knee in, right knee estimated), printing the knee estimate's error.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "tandem/eval/offline.hpp"
#include "tandem/fit/signal.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/table.hpp"

namespace tandem::app {
namespace {

struct DemoOptions {
  std::string params = "params/clme/vallery2009_level.json";
  std::vector<std::string> trials = {"data/btk_plugingait/PiG_Motion3_FF_angles.csv",
                                     "data/btk_plugingait/PiG_Motion-FlatFoot-Full_angles.csv"};
  bool json = false;
};

int run_demo(const DemoOptions& o) {
  const std::string ppath = resource_path(o.params);
  const io::LoadedClme<double> loaded = io::load_clme<double>(ppath);
  nlohmann::json out;
  out["params"] = {{"path", o.params}, {"name", loaded.info.name}, {"hash", loaded.info.hash}};
  if (!o.json) {
    std::printf("tandem demo: CLME preset '%s' (%s, hash %s)\n", loaded.info.name.c_str(), o.params.c_str(),
                loaded.info.hash.c_str());
    std::printf("input: sound side = left hip + knee (angles, central-difference velocities); truth: right knee\n\n");
    std::printf("%-44s %8s %14s %14s %14s\n", "trial", "samples", "RMSE raw deg", "RMSE KF deg", "RMSE KF deg/s");
  }
  for (const std::string& rel : o.trials) {
    const io::Table t = io::read_table(resource_path(rel));
    const Eigen::VectorXd time = t.column("time_s");
    const double d2r = kPi<double> / 180.0;
    Eigen::MatrixXd H(t.rows(), 4);
    H.col(0) = t.column("hip_flexion_l_deg") * d2r;
    H.col(1) = t.column("knee_flexion_l_deg") * d2r;
    H.col(2) = fit::derivative(time, H.col(0));
    H.col(3) = fit::derivative(time, H.col(1));
    const Eigen::VectorXd knee = t.column("knee_flexion_r_deg") * d2r;
    const Eigen::VectorXd knee_vel = fit::derivative(time, knee);
    const eval::ClmeOfflineResult r = eval::run_clme_offline(loaded.params, time, H);
    const double raw = fit::rmse(r.raw.col(0), knee) / d2r;
    const double kf = fit::rmse(r.filtered.col(0), knee) / d2r;
    const double kfv = fit::rmse(r.filtered.col(1), knee_vel) / d2r;
    out["trials"].push_back({{"trial", rel}, {"samples", t.rows()}, {"rmse_raw_deg", raw}, {"rmse_kf_deg", kf},
                             {"rmse_kf_velocity_degps", kfv}});
    if (!o.json) std::printf("%-44s %8ld %14.2f %14.2f %14.1f\n", rel.c_str(), static_cast<long>(t.rows()), raw, kf, kfv);
  }
  if (o.json) std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

const RegisterCommand reg("demo", [](CLI::App& app) -> std::function<int()> {
  auto opts = std::make_shared<DemoOptions>();
  CLI::App* sub = app.add_subcommand("demo", "Run the main job on bundled data (no hardware needed)");
  sub->add_option("--params", opts->params, "CLME parameter file")->capture_default_str();
  sub->add_option("--trial", opts->trials, "Angle CSV trial(s) (time_s, hip/knee flexion l/r in deg)");
  sub->add_flag("--json", opts->json, "Machine-readable output");
  return [opts] { return run_demo(*opts); };
});

}  // namespace
}  // namespace tandem::app
