// `tandem demo`: the main job on bundled data, no hardware and no other input (docs/simulation.md,
// "make demo").
//  1. Closed-loop simulation (level 1) of the three controllers on the same scenario (default: steady
//     walking built from the bundled BTK trial PiG_Motion3_FF, right knee prosthetic):
//       CLME fitted on the other bundled trial (leave-one-trial-out; the paper's preset was fitted to
//       another subject and sensors and is biased on this data, see section 2), MLCM with the paper's
//       subject-1 preset, FSM with its default preset; each behind its supervisor, plus one run each
//       with a missed heel strike; when MuJoCo is built in, the same three stacks on the level-2 walker
//       following the recorded trial. One run directory per run under --out, side-by-side tables, and
//       the HTML report of `tandem report` (gnuplot figures) in --out/report/.
//  2. The offline CLME estimate on the bundled recordings (paper preset vs. leave-one-trial-out fit).
//  3. `tandem eval` on the bundled Schreiber C3D trials (5 subjects): every estimator fitted on the
//     other subjects and scored on the held-out one, with its HTML page in --out/eval/.
// The work is the libraries' (runtime::run_sim_job, eval::compare_clme_offline and fit_clme_on,
// eval::run_eval_job, eval::write_report); this file chooses the runs and prints the tables.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "tandem/eval/eval_job.hpp"
#include "tandem/eval/offline.hpp"
#include "tandem/eval/report.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/run_record.hpp"
#include "tandem/runtime/sim_job.hpp"
#include "tandem/sim/faults.hpp"
#include "tandem/sim/scenarios.hpp"

namespace tandem::app {
namespace {

using eval::EvalJob;
using eval::EvalJobResult;
using runtime::SimJob;
using runtime::SimJobResult;

struct DemoOptions {
  std::string params = "preset:clme/vallery2009_level";
  std::vector<std::string> trials = {"data:btk_plugingait/PiG_Motion3_FF_angles.csv",
                                     "data:btk_plugingait/PiG_Motion-FlatFoot-Full_angles.csv"};
  std::string out = "demo_out";
  std::string scenario = "steady";
  std::string fault = "missed_heel_strike@8.5-9.6";
  int level = 1;
  bool json = false;
  bool offline = true;
  bool walker = true;
  bool evaluation = true;
  bool force = false;
};

// ---- 3. leave-one-subject-out evaluation on the bundled Schreiber trials ----------------------

constexpr const char* kEvalTrials[] = {"2014001_C4_05", "2014001_C5_01", "2014004_C4_02", "2014004_C5_01",
                                       "2014007_C4_04", "2014007_C5_04", "2014014_C4_05", "2014014_C5_04",
                                       "2014015_C4_04", "2014015_C5_03"};

void run_evaluation(const DemoOptions& o, nlohmann::json& out) {
  EvalJob job;
  for (const char* t : kEvalTrials) job.c3d.push_back(std::string("data:schreiber2019_subset/") + t + ".c3d");
  job.report = (std::filesystem::path(o.out) / "eval").string();
  job.force = o.force;
  job.data_root = data_root();
  job.command = "tandem eval --c3d data/schreiber2019_subset/<10 trials>.c3d --report " + job.report + " (run by tandem demo)";
  const EvalJobResult r = eval::run_eval_job(job);
  out["evaluation"] = r.to_json();
  if (o.json) return;
  std::printf("\n3. Knee estimators on unseen subjects (tandem eval): leave one subject out over the %zu bundled\n"
              "  Schreiber 2019 subjects (%zu C3D marker trials, both sides, %zu whole strides); each method fitted on\n"
              "  the other subjects, the held-out one replayed through step()\n\n",
              r.result.subjects.size(), job.c3d.size(), r.result.strides);
  std::printf("%s", eval::benchmark_table(r.result).c_str());
  for (const auto& w : r.report_warnings) std::fprintf(stderr, "tandem demo: eval report: %s\n", w.c_str());
  std::printf("  Page: %s (docs/evaluation.md)\n", r.report_html.c_str());
}

// ---- 2. offline CLME (the demo before the simulation existed) ----------------------------------

void run_offline(const DemoOptions& o, const io::LoadedClme<double>& loaded,
                 const std::vector<std::vector<eval::SagittalTrial>>& per_file, nlohmann::json& out) {
  const eval::ClmeOfflineComparison c = eval::compare_clme_offline(loaded.params, per_file);
  auto row = [&](const char* section, const eval::ClmeOfflineRow& r) {
    const eval::ClmeOfflineErrors& e = r.errors;
    out[section].push_back({{"trial", r.trial}, {"samples", r.samples}, {"rmse_raw_deg", e.raw_deg},
                            {"rmse_kf_deg", e.kf_deg}, {"rmse_kf_velocity_degps", e.kf_degps},
                            {"samples_with_faults", e.faulty}});
    if (!o.json)
      std::printf("  %-42s %7ld %10.2f %10.2f %12.1f %8d\n", r.trial.c_str(), static_cast<long>(r.samples), e.raw_deg,
                  e.kf_deg, e.kf_degps, e.faulty);
  };
  auto header = [] {
    std::printf("  %-42s %7s %10s %10s %12s %8s\n", "trial (sound->estimated)", "samples", "raw deg", "KF deg", "KF deg/s",
                "faulty");
  };
  if (!o.json) {
    std::printf("\n2. Offline CLME estimate on the bundled recordings (sound hip + knee in, other knee estimated)\n");
    std::printf("  a. Paper preset '%s' (%s, hash %s)\n", loaded.info.name.c_str(), o.params.c_str(), loaded.info.hash.c_str());
    header();
  }
  for (const auto& r : c.preset) row("paper_preset", r);
  if (!o.json) {
    std::printf("  b. CLME fitted on the other bundled trial, both legs; Kalman noise from its residuals\n");
    header();
  }
  for (const auto& r : c.leave_one_file_out) row("leave_one_trial_out", r);
  if (!o.json)
    std::printf("  The preset was fitted to another subject and other sensors (goniometers, 3 km/h): its velocity\n"
                "  offset k2 = -573.82 deg/s presumes that subject's mean hip and knee angles, so on this data the\n"
                "  regressed velocity is biased. The Kalman filter gates angle and velocity separately and estimates\n"
                "  the velocity's offset, so its output stays at or below the raw regression's error (docs/clme.md);\n"
                "  the fitted CLME is still 2-4 deg better, which is why the simulation above uses it.\n");
}

// ---- the report ---------------------------------------------------------------------------------

/// The demo's report: `tandem report` over every run directory of the demo (gnuplot figures, metrics
/// side by side, parameter hashes, commands). Returns the path of index.html.
std::string write_demo_report(const std::vector<std::string>& run_dirs, const std::string& out_dir, bool quiet,
                              io::Overwrite ow) {
  std::vector<std::pair<std::string, io::RunRecord>> runs;
  for (const std::string& d : run_dirs) runs.emplace_back(std::filesystem::path(d).filename().string(), io::read_run(d));
  io::StagedDirectory staged(out_dir, ow, "index.html");
  eval::ReportOptions ro;
  ro.out_dir = staged.path();
  ro.command = invocation().empty() ? "tandem demo" : invocation();
  const eval::ReportResult rr = eval::write_report(runs, ro);
  staged.commit();
  if (!quiet)
    for (const std::string& w : rr.warnings) std::fprintf(stderr, "tandem demo: report: %s\n", w.c_str());
  return (std::filesystem::path(staged.target()) / "index.html").string();
}

// ---- 1. the simulation comparison ---------------------------------------------------------------

struct Row {
  const char* key;
  const char* label;
  int decimals;
};
constexpr Row kRows[] = {
    {"knee_rmse_deg", "knee vs recorded, RMSE deg", 2},
    {"knee_correlation", "knee vs recorded, r", 3},
    {"peak_flexion_error_deg", "peak swing flexion error, deg", 2},
    {"peak_timing_error_pct", "peak flexion timing error, % cycle", 2},
    {"ref_rmse_deg", "knee vs own reference, RMSE deg", 2},
    {"max_abs_torque_nm", "max |torque|, N m", 1},
    {"rms_torque_nm", "RMS torque, N m", 1},
    {"torque_limit_nm", "supervisor torque limit, N m", 0},
    {"knee_min_deg", "knee min, deg", 1},
    {"knee_max_deg", "knee max, deg", 1},
    {"actuator_abs_work_j", "actuator |work|, J", 1},
    {"faulty_step_fraction", "steps with fault bits", 3},
    {"heel_strikes_detected", "heel strikes detected", 0},
    {"heel_strikes_expected", "heel strikes in the scenario", 0},
    {"supervisor_latched", "supervisor latched (1 = yes)", 0},
};

int run_demo(const DemoOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  namespace fs = std::filesystem;
  // The demo's folder: refused when it exists, unless --force (then each run directory, the report and
  // the fitted file inside are replaced, each only if tandem wrote it; nothing else is removed).
  const io::Overwrite ow = o.force ? io::Overwrite::kReplace : io::Overwrite::kRefuse;
  io::check_output_free(o.out, ow);
  const std::string params = resolve_input(o.params);
  const io::LoadedClme<double> loaded = io::load_clme<double>(params);
  std::vector<std::vector<eval::SagittalTrial>> per_file;
  for (const std::string& spec : o.trials) {
    const std::string path = resolve_input(spec);
    per_file.push_back({eval::sagittal_trial_from_csv(path, "l"), eval::sagittal_trial_from_csv(path, "r")});
  }

  // CLME for the simulation: fitted on every bundled trial except the first (the scenario's).
  std::vector<eval::SagittalTrial> train;
  for (std::size_t j = 1; j < per_file.size(); ++j) train.insert(train.end(), per_file[j].begin(), per_file[j].end());
  if (train.empty()) train = per_file[0];
  const ClmeParams<double> fitted = eval::fit_clme_on(train, loaded.params);
  fs::create_directories(fs::path(o.out) / "params");
  const std::string clme_path = (fs::path(o.out) / "params" / "clme_fitted_btk.json").string();
  io::ClmeFileMeta meta;
  meta.name = "clme_fitted_btk";
  meta.source = "tandem demo: fitted (BLUE, Eq. 2-6) on the bundled trial(s) other than the scenario's; "
                "filter, limits and controller from " + io::absolute_path(params) + " (hash " + loaded.info.hash + ")";
  meta.inputs = loaded.inputs;
  meta.outputs = loaded.outputs;
  meta.write_prosthetic_side = true;  // fitted on both legs of every trial: "any"
  io::save_clme(clme_path, fitted, meta);

  struct Entry {
    std::string name, params;
  };
  const std::vector<Entry> controllers = {{"clme", clme_path},
                                          {"mlcm", resolve_input(runtime::default_params("mlcm"))},
                                          {"fsm", resolve_input(runtime::default_params("fsm"))}};
  std::vector<SimJobResult> results, fault_results;
  std::vector<std::string> dirs;
  // The fault run of each controller: level 1 only (the walker has no fault injector), and only when the
  // fault starts within the scenario (e.g. the ~3 s `recorded` trial ends before the default window).
  std::string fault_skipped;
  bool with_fault = !o.fault.empty();
  if (with_fault && o.level != 1) {
    with_fault = false;
    fault_skipped = "fault runs skipped: faults are injected at level 1 only";
  } else if (with_fault) {
    const sim::FaultSpec f = sim::parse_fault(o.fault);
    const sim::Scenario sc = sim::make_scenario(o.scenario, sim::ScenarioOptions{},
                                                [](const std::string& p) { return bundled(p); });
    if (f.t0 > sc.t(sc.t.size() - 1)) {
      with_fault = false;
      fault_skipped = "fault runs skipped: '" + o.fault + "' starts after scenario '" + o.scenario + "' ends";
    }
  }
  for (const Entry& e : controllers) {
    SimJob job;
    job.data_root = data_root();
    job.command = invocation();
    job.params = e.params;
    job.scenario = o.scenario;
    job.level = o.level;
    job.out = (fs::path(o.out) / ("sim_" + e.name)).string();
    job.force = o.force;
    results.push_back(runtime::run_sim_job(job));
    dirs.push_back(job.out);
    if (with_fault) {
      job.faults = {o.fault};
      job.out = (fs::path(o.out) / ("sim_" + e.name + "_fault")).string();
      fault_results.push_back(runtime::run_sim_job(job));
      dirs.push_back(job.out);
    }
  }
  // Level 2 (when built): the same three stacks on the MuJoCo walker following the recorded trial.
  std::vector<SimJobResult> walker_results;
  if (o.walker && o.level == 1 && runtime::level2_available()) {
    for (const Entry& e : controllers) {
      SimJob job;
      job.data_root = data_root();
      job.command = invocation();
      job.params = e.params;
      job.scenario = "recorded";
      job.level = 2;
      job.out = (fs::path(o.out) / ("walker_" + e.name)).string();
      job.force = o.force;
      walker_results.push_back(runtime::run_sim_job(job));
      dirs.push_back(job.out);
    }
  }
  const std::string report = write_demo_report(dirs, (fs::path(o.out) / "report").string(), o.json, ow);

  nlohmann::json out;
  if (!o.json) {
    std::printf("tandem demo: level-%d closed-loop simulation on scenario '%s' (bundled data only)\n\n", o.level,
                results[0].scenario.c_str());
    std::printf("1. The three controllers, each behind its supervisor on its paper's actuator\n");
    std::printf("  %-38s", "");
    for (const auto& r : results) std::printf(" %10s", r.controller.c_str());
    std::printf("\n  %-38s", "parameters");
    for (const auto& r : results) std::printf(" %10.10s", r.params_name.c_str());
    std::printf("\n  %-38s", "control rate, Hz / transmission");
    for (const auto& r : results) std::printf("  %4.0f/%3.0f:1", r.rate_hz, r.transmission_ratio);
    std::printf("\n");
    for (const Row& row : kRows) {
      std::printf("  %-38s", row.label);
      for (const auto& r : results) {
        const auto it = r.metrics.values.find(row.key);
        if (it == r.metrics.values.end())
          std::printf(" %10s", "-");
        else
          std::printf(" %10.*f", row.decimals, it->second);
      }
      std::printf("\n");
    }
    std::printf("  %-38s", "bounds (torque, angle) held");
    for (const auto& r : results)
      std::printf(" %10s", r.metrics.torque_within_limit && r.metrics.angle_within_limits ? "yes" : "NO");
    std::printf("\n");
    if (!fault_skipped.empty()) std::printf("\n  (%s)\n", fault_skipped.c_str());
    if (!fault_results.empty()) {
      std::printf("\n  With the fault %s (one stance load pulse removed):\n", o.fault.c_str());
      auto frow = [&](const char* label, auto get, int decimals) {
        std::printf("  %-38s", label);
        for (const auto& r : fault_results) {
          if (r.outcomes.empty()) {
            std::printf(" %10s", "-");
            continue;
          }
          const double v = get(r.outcomes[0]);
          if (v < 0)
            std::printf(" %10s", "never");
          else
            std::printf(" %10.*f", decimals, v);
        }
        std::printf("\n");
      };
      frow("max |torque| until recovery, N m", [](const sim::FaultOutcome& f) { return f.max_abs_torque; }, 1);
      frow("recovery (knee within 5 deg of", [](const sim::FaultOutcome& f) { return f.recovery_time; }, 3);
      std::printf("  %-38s\n", "  the fault-free run for 0.5 s), s");
      frow("supervisor latched (1 = yes)", [](const sim::FaultOutcome& f) { return f.latched ? 1.0 : 0.0; }, 0);
      std::printf("  %-38s", "bounds (torque, angle) held");
      for (const auto& r : fault_results)
        std::printf(" %10s", r.metrics.torque_within_limit && r.metrics.angle_within_limits ? "yes" : "NO");
      std::printf("\n");
    }
    if (!walker_results.empty()) {
      std::printf("\n  Level 2: MuJoCo planar walker following the recorded trial (both legs), same stacks\n");
      struct WRow {
        const char* key;
        const char* label;
        double scale;
        int decimals;
      };
      const WRow wrows[] = {{"knee_rmse_deg", "knee vs recorded, RMSE deg", 1, 2},
                            {"ref_rmse_deg", "knee vs own reference, RMSE deg", 1, 2},
                            {"max_abs_torque_command_nm", "max |commanded torque|, N m", 1, 1},
                            {"stance_percent_prosthetic", "prosthetic stance, % cycle", 1, 1},
                            {"stance_percent_sound", "sound stance, % cycle", 1, 1},
                            {"stride_length_prosthetic_m", "prosthetic stride, m", 1, 2},
                            {"min_toe_clearance_prosthetic_m", "min toe clearance in swing, mm", 1000, 1},
                            {"support_fz_body_weight", "pelvis support, % body weight", 100, 1},
                            {"support_my_peak_nm", "peak pitch support, N m", 1, 0}};
      for (const WRow& row : wrows) {
        std::printf("  %-38s", row.label);
        for (const auto& r : walker_results) {
          const auto it = r.metrics.values.find(row.key);
          if (it == r.metrics.values.end() || !std::isfinite(it->second))
            std::printf(" %10s", "-");
          else
            std::printf(" %10.*f", row.decimals, it->second * row.scale);
        }
        std::printf("\n");
      }
      std::printf("  %-38s", "bounds (torque, angle) held");
      for (const auto& r : walker_results)
        std::printf(" %10s", r.metrics.torque_within_limit && r.metrics.angle_within_limits ? "yes" : "NO");
      std::printf("\n  (a pelvis support holds the walker up; its share is the price of having no trunk balance)\n");
    }
    std::printf("\n  Run directories: %s/sim_*, %s/walker_*  (tandem report reads them)\n  Report: %s\n", o.out.c_str(),
                o.out.c_str(), report.c_str());
    std::printf("  CLME: fitted on the other bundled trial (%s); MLCM: paper preset (subject 1 of Lv et al.);\n"
                "  FSM: default preset. Level 1: the knee on a prescribed thigh with synthesised stance loads, no\n"
                "  balance and no ground contact of the foot (docs/simulation.md).\n",
                clme_path.c_str());
  }
  for (const auto& r : results) out["simulation"].push_back(r.to_json());
  for (const auto& r : fault_results) out["simulation_fault"].push_back(r.to_json());
  for (const auto& r : walker_results) out["simulation_level2"].push_back(r.to_json());
  if (!fault_skipped.empty()) out["fault_skipped"] = fault_skipped;
  out["report"] = report;
  if (o.offline) run_offline(o, loaded, per_file, out);
  if (o.evaluation) run_evaluation(o, out);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  out["elapsed_s"] = secs;
  if (o.json)
    std::printf("%s\n", out.dump(2).c_str());
  else
    std::printf("\ntandem demo finished in %.1f s\n", secs);
  return 0;
}

const RegisterCommand reg("demo", [](CLI::App& app) -> std::function<int()> {
  auto opts = std::make_shared<DemoOptions>();
  CLI::App* sub = app.add_subcommand("demo", "Run the main job on bundled data (no hardware needed)");
  sub->add_option("--out", opts->out, "Output folder (run directories, fitted CLME, report.html); refused if it exists, unless --force")
      ->capture_default_str();
  sub->add_flag("--force", opts->force, "Replace the outputs of an earlier demo in --out (only what the demo writes)");
  sub->add_option("--scenario", opts->scenario, "Scenario of the comparison (see tandem sim --help)")->capture_default_str();
  sub->add_option("--fault", opts->fault, "Fault of the second run of each controller (empty: none)")->capture_default_str();
  sub->add_option("--level", opts->level, "Simulation level of the comparison (1: knee plant; 2: MuJoCo walker)")
      ->capture_default_str();
  sub->add_flag("!--no-walker", opts->walker, "At level 1, skip the extra level-2 (MuJoCo walker) runs");
  sub->add_option("--params", opts->params, "CLME preset (filter, limits, controller) for the fit and section 2 (a file or preset:<name>)")
      ->capture_default_str();
  sub->add_option("--trial", opts->trials,
                  "Angle CSV trial(s): time_s, hip/knee_flexion_{l,r}_deg (section 2; files or data:<path>)");
  sub->add_flag("!--no-offline", opts->offline, "Skip section 2 (offline CLME)");
  sub->add_flag("!--no-eval", opts->evaluation, "Skip section 3 (leave-one-subject-out evaluation)");
  sub->add_flag("--json", opts->json, "Machine-readable output");
  return [opts] { return run_demo(*opts); };
});

}  // namespace
}  // namespace tandem::app
