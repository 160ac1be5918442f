// `tandem replay`: a controller with its parameter file over a recorded trial, sample by sample through
// its real step() (docs/replay.md). Writes a run directory (io::RunRecord: run.json + timeseries.csv)
// that `tandem report` renders; with --manifest, every trial of a manifest into one folder with a
// summary across the trials. The engine is tandem::eval (replay.hpp, replay_trial.hpp); this file
// only parses options and prints.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>

#include "command.hpp"
#include "tandem/eval/fault_summary.hpp"
#include "progress.hpp"
#include "tandem/eval/replay_trial.hpp"
#include "tandem/io/csv_reader.hpp"
#include "tandem/io/files.hpp"
#include "tandem/io/manifest.hpp"

namespace tandem::app {
namespace {

namespace fs = std::filesystem;

struct ReplayOptions {
  std::string controller;  // "" = from the params file
  std::string params, trial, map, events, grf, grf_map, out, event_labels;
  std::string manifest, manifest_base;
  std::string prosthetic_side = "right";  // add_prosthetic_side_option: "left" | "right"
  std::string scalar = "double";
  double velocity_cutoff = 0, synth_load = 700, reference_speed = std::nan("");
  bool json = false;
  bool force = false;
};

// One trial: the record (not yet written) and the files it read.
template <typename S>
io::RunRecord replay_one(const ReplayOptions& o, const std::string& params, eval::ReplayTrialOptions to) {
  eval::ReplayController<S> rc = eval::load_replay_controller<S>(params, o.controller);
  to.hip_angle_def = rc.info.hip_angle_def;
  to.velocity_cutoff_hz = o.velocity_cutoff;
  to.synth_load_n = o.synth_load;
  to.reference_speed = o.reference_speed;
  if (!o.event_labels.empty()) to.event_vocabulary = io::load_event_vocabulary(resolve_input(o.event_labels));
  const eval::ReplayInputs in = eval::load_replay_trial(to);
  eval::ReplayMeta meta;
  meta.params_path = io::absolute_path(params);
  meta.params_name = rc.info.name;
  meta.params_hash = rc.info.hash;
  meta.command = invocation();
  meta.transmission_ratio = rc.transmission_ratio;
  if (rc.info.method == "clme" && rc.info.hip_angle_def != io::HipAngleDef::kHipJoint)
    meta.notes.push_back("CLME parameters expect a thigh inclination; the replay feeds the sound-side hip joint angle");
  io::RunRecord r = eval::replay(*rc.controller, in, meta);
  r.files.push_back(io::used_file("params", params));
  for (const auto& [role, path] : in.files) r.files.push_back(io::used_file(role, path));
  if (!o.event_labels.empty()) r.files.push_back(io::used_file("event_labels", resolve_input(o.event_labels)));
  return r;
}

io::RunRecord replay_trial(const ReplayOptions& o, const std::string& params, const eval::ReplayTrialOptions& to) {
  return o.scalar == "float" ? replay_one<float>(o, params, to) : replay_one<double>(o, params, to);
}

FaultCounters faults_of(const io::RunRecord& r) {
  const int c = r.column_index("faults");
  if (c < 0) return FaultCounters{};
  return eval::fault_counters_of(r.series.col(c));
}

std::vector<std::string> warnings_of(const io::RunRecord& r) {
  std::vector<std::string> w;
  for (const auto& n : r.notes)
    if (n.rfind("warning: ", 0) == 0) w.push_back(n.substr(9));
  return w;
}

nlohmann::json metrics_json(const io::RunRecord& r) {
  nlohmann::json m = nlohmann::json::object();
  for (const auto& [k, v] : r.metrics) m[k] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  return m;
}

// The sound leg ('L' / 'R', the eval library's form) of a prosthetic side.
char sound_letter(io::Side prosthetic) { return io::side_letter(io::other_side(prosthetic)); }

// A parameter file recorded for the other leg is refused before any work (ParamError, exit 1).
void check_params_side(const std::string& params, io::Side side, const std::string& from) {
  io::check_prosthetic_side(io::read_param_info(params), side, from);
}

// ---- one trial -------------------------------------------------------------------------------

int replay_single(const ReplayOptions& o) {
  const std::string params = resolve_input(o.params);
  eval::ReplayTrialOptions to;
  to.trial = resolve_input(o.trial);
  to.map = o.map.rfind("builtin:", 0) == 0 ? o.map : resolve_input(o.map);
  to.events = resolve_input(o.events);
  to.grf = resolve_input(o.grf);
  to.grf_map = resolve_input(o.grf_map);
  const io::Side side = prosthetic_side_of(o.prosthetic_side);
  to.sound_side = sound_letter(side);
  check_params_side(params, side, "--prosthetic-side " + o.prosthetic_side);
  refuse_output_is_input("--out", o.out,
                         {{"--params", params}, {"--trial", to.trial}, {"--map", to.map}, {"--events", to.events},
                          {"--grf", to.grf}, {"--grf-map", to.grf_map}, {"--event-labels", o.event_labels}});
  const io::Overwrite ow = o.force ? io::Overwrite::kReplace : io::Overwrite::kRefuse;
  io::check_output_free(o.out, ow);  // before the work
  const io::RunRecord r = replay_trial(o, params, to);
  io::write_run(o.out, r, ow);
  const FaultCounters fc = faults_of(r);
  const std::vector<std::string> warnings = warnings_of(r);
  for (const auto& w : warnings) std::fprintf(stderr, "tandem replay: warning: %s\n", w.c_str());
  if (o.json) {
    nlohmann::json j;
    j["out"] = o.out;
    j["controller"] = r.controller;
    j["params"] = {{"path", r.params_path}, {"name", r.params_name}, {"hash", r.params_hash}};
    j["input"] = r.input;
    for (const auto& u : r.files) j["files"].push_back({{"role", u.role}, {"path", u.path}, {"hash", u.hash}});
    j["rows"] = r.series.rows();
    j["metrics"] = metrics_json(r);
    j["faults"] = eval::fault_summary_json(fc);
    j["fault_bits"] = eval::fault_bit_table_json();
    j["warnings"] = warnings;
    j["notes"] = r.notes;
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("tandem replay: %s (%s, hash %s) over %s: %lld samples -> %s\n", r.controller.c_str(),
              r.params_name.c_str(), r.params_hash.c_str(), r.input.c_str(), static_cast<long long>(r.series.rows()),
              o.out.c_str());
  for (const auto& [k, v] : r.metrics)
    if (k.rfind("fault_", 0) != 0) std::printf("  %-34s %12.4f\n", k.c_str(), v);
  std::printf("  %s\n", eval::fault_summary_text(fc).c_str());
  for (const auto& n : r.notes)
    if (n.rfind("warning: ", 0) != 0) std::printf("  note: %s\n", n.c_str());
  return 0;
}

// ---- every trial of a manifest ---------------------------------------------------------------

struct BatchRun {
  std::string name, subject, trial, dir, error;
  char prosthetic_side = 'R';
  io::RunRecord record;
  FaultCounters faults;
  std::vector<std::string> warnings;
};

// A folder name for run k: "03_<trial name without extension>[_left|_right]", safe characters only.
std::string run_dir_name(std::size_t k, std::size_t total, const std::string& name, const std::string& side_suffix) {
  std::string stem = fs::path(name).stem().string();
  for (char& c : stem)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) c = '_';
  char b[16];
  std::snprintf(b, sizeof b, "%0*zu_", total >= 100 ? 3 : 2, k + 1);
  return b + stem + side_suffix;
}

nlohmann::json across_trials(const std::vector<BatchRun>& runs) {
  std::map<std::string, std::vector<double>> vals;
  for (const auto& r : runs)
    if (r.error.empty())
      for (const auto& [k, v] : r.record.metrics)
        if (std::isfinite(v)) vals[k].push_back(v);
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [k, v] : vals) {
    double mean = 0, sd = 0, lo = v[0], hi = v[0];
    for (double x : v) {
      mean += x;
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    mean /= static_cast<double>(v.size());
    for (double x : v) sd += (x - mean) * (x - mean);
    sd = v.size() > 1 ? std::sqrt(sd / static_cast<double>(v.size() - 1)) : 0.0;
    out[k] = {{"runs", v.size()}, {"mean", mean}, {"sd", sd}, {"min", lo}, {"max", hi}};
  }
  return out;
}

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return q + "\"";
}

int replay_manifest(const ReplayOptions& o) {
  const std::string params = resolve_input(o.params);
  const std::string manifest = resolve_input(o.manifest);
  const io::TrialManifest man = io::read_trial_manifest(manifest, o.manifest_base);
  refuse_output_is_input("--out", o.out, {{"--params", params}, {"--manifest", manifest}});
  const io::Overwrite ow = o.force ? io::Overwrite::kReplace : io::Overwrite::kRefuse;
  io::check_output_free(o.out, ow);
  // which sides: the manifest's prosthetic_side (both: each trial twice), else --prosthetic-side
  std::vector<char> sound_sides;
  if (man.prosthetic_side == "left") sound_sides = {'R'};
  else if (man.prosthetic_side == "right") sound_sides = {'L'};
  else if (man.prosthetic_side == "both") sound_sides = {'R', 'L'};
  else sound_sides = {sound_letter(prosthetic_side_of(o.prosthetic_side))};
  for (char ss : sound_sides)
    check_params_side(params, io::other_side(io::side_of_letter(ss)),
                      man.prosthetic_side.empty() ? "--prosthetic-side " + o.prosthetic_side
                                                  : manifest + ": prosthetic_side " + man.prosthetic_side);

  io::StagedDirectory out(o.out, ow, "summary.json");
  std::vector<BatchRun> runs;
  const std::size_t total = man.trials.size() * sound_sides.size();
  Progress bar("tandem replay");
  std::size_t done = 0;
  for (const io::TrialSpec& spec : man.trials)
    for (char ss : sound_sides) {
      BatchRun b;
      b.name = spec.name;
      b.subject = spec.subject;
      b.trial = spec.file;
      b.prosthetic_side = ss == 'L' ? 'R' : 'L';
      const std::string suffix = sound_sides.size() > 1 ? (b.prosthetic_side == 'L' ? "_left" : "_right") : "";
      b.dir = run_dir_name(done, total, spec.name, suffix);
      eval::ReplayTrialOptions to;
      to.trial = spec.file;
      to.map = spec.map;
      to.sound_side = ss;
      try {
        b.record = replay_trial(o, params, to);
        b.record.files.push_back(io::used_file("manifest", manifest));
        io::write_run((fs::path(out.path()) / b.dir).string(), b.record, io::Overwrite::kRefuse);
        b.faults = faults_of(b.record);
        b.warnings = warnings_of(b.record);
      } catch (const std::exception& e) {
        b.error = e.what();
      }
      runs.push_back(std::move(b));
      bar(++done, total);
    }

  // summary.json: every run with its metrics, faults and warnings, and the across-trials statistics
  nlohmann::json j;
  j["kind"] = "replay_summary";
  j["manifest"] = io::absolute_path(manifest);
  j["trials_base"] = man.base;
  j["params"] = {{"path", io::absolute_path(params)}, {"hash", io::file_hash(params)}};
  j["command"] = invocation();
  j["fault_bits"] = eval::fault_bit_table_json();
  std::size_t failed = 0;
  std::set<std::string> keys;
  for (const auto& b : runs) {
    nlohmann::json r = {{"name", b.name},
                        {"subject", b.subject},
                        {"trial", b.trial},
                        {"prosthetic_side", b.prosthetic_side == 'L' ? "left" : "right"}};
    if (!b.error.empty()) {
      r["error"] = b.error;
      ++failed;
    } else {
      r["run_dir"] = b.dir;
      r["controller"] = b.record.controller;
      r["samples"] = b.record.series.rows();
      r["metrics"] = metrics_json(b.record);
      r["faults"] = eval::fault_summary_json(b.faults);
      r["warnings"] = b.warnings;
      for (const auto& [k, v] : b.record.metrics) keys.insert(k);
    }
    j["runs"].push_back(r);
  }
  j["runs_ok"] = runs.size() - failed;
  j["runs_failed"] = failed;
  j["across_trials"] = across_trials(runs);
  io::write_file_atomic((fs::path(out.path()) / "summary.json").string(), j.dump(2) + "\n", io::Overwrite::kRefuse);
  // summary.csv: one row per run, every metric a column
  std::string csv = "name,subject,prosthetic_side,run_dir,error,warnings";
  for (const auto& k : keys) csv += "," + k;
  csv += "\n";
  for (const auto& b : runs) {
    csv += csv_cell(b.name) + "," + csv_cell(b.subject) + "," + (b.prosthetic_side == 'L' ? "left" : "right") + "," +
           (b.error.empty() ? b.dir : "") + "," + csv_cell(b.error) + "," + std::to_string(b.warnings.size());
    for (const auto& k : keys) {
      csv += ",";
      if (auto it = b.record.metrics.find(k); b.error.empty() && it != b.record.metrics.end() && std::isfinite(it->second)) {
        char v[32];
        std::snprintf(v, sizeof v, "%.10g", it->second);
        csv += v;
      }
    }
    csv += "\n";
  }
  io::write_file_atomic((fs::path(out.path()) / "summary.csv").string(), csv, io::Overwrite::kRefuse);
  out.commit();

  for (const auto& b : runs) {
    if (!b.error.empty()) std::fprintf(stderr, "tandem replay: error: %s: %s\n", b.name.c_str(), b.error.c_str());
    for (const auto& w : b.warnings) std::fprintf(stderr, "tandem replay: warning: %s: %s\n", b.name.c_str(), w.c_str());
  }
  if (o.json) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("tandem replay: %zu runs of %zu trials in %s (%zu failed) -> %s\n", runs.size(), man.trials.size(),
                manifest.c_str(), failed, o.out.c_str());
    std::printf("  %-32s %-9s %-5s %8s %6s %10s %12s %8s\n", "trial", "subject", "side", "samples", "cycles",
                "faulty", "max|tau| Nm", "warnings");
    for (const auto& b : runs) {
      if (!b.error.empty()) {
        std::printf("  %-32s %-9s %-5s  FAILED (see stderr)\n", b.name.c_str(), b.subject.c_str(),
                    b.prosthetic_side == 'L' ? "left" : "right");
        continue;
      }
      auto m = [&](const char* k) {
        auto it = b.record.metrics.find(k);
        return it == b.record.metrics.end() ? std::nan("") : it->second;
      };
      std::printf("  %-32s %-9s %-5s %8lld %6.0f %10llu %12.2f %8zu\n", b.name.c_str(), b.subject.c_str(),
                  b.prosthetic_side == 'L' ? "left" : "right", static_cast<long long>(b.record.series.rows()),
                  m("cycles"), static_cast<unsigned long long>(b.faults.faulty_steps), m("max_abs_torque_nm"),
                  b.warnings.size());
    }
    const nlohmann::json& at = j["across_trials"];
    for (auto it = at.begin(); it != at.end(); ++it)
      if (it.key().find("rmse") != std::string::npos || it.key().find("correlation") != std::string::npos)
        std::printf("  across trials: %-34s mean %10.4f  sd %10.4f  (%d runs)\n", it.key().c_str(),
                    it.value()["mean"].get<double>(), it.value()["sd"].get<double>(), it.value()["runs"].get<int>());
    std::printf("  summary: %s/summary.json, %s/summary.csv\n", o.out.c_str(), o.out.c_str());
  }
  return failed ? 1 : 0;
}

const RegisterCommand reg("replay", [](CLI::App& app) -> std::function<int()> {
  auto o = std::make_shared<ReplayOptions>();
  CLI::App* s = app.add_subcommand("replay", "Replay a controller over a recorded trial (open loop) and write a run directory");
  s->add_option("--controller", o->controller, "clme, mlcm, fsm or phase (default: the params file's \"method\")")
      ->check(CLI::IsMember({"clme", "mlcm", "fsm", "phase"}));
  s->add_option("--params", o->params, "Controller parameter file, or preset:<method>/<name> (bundled)")->required();
  auto* tr = s->add_option("--trial", o->trial,
                           "Recorded trial: angle CSV, OpenSim IK .mot/.sto, or C3D (angle points or markers; data:<path> "
                           "for bundled data)");
  auto* mf = s->add_option("--manifest", o->manifest,
                           "Replay every trial of a manifest (as tandem fit clme) into --out, one run directory each, "
                           "with summary.json and summary.csv across the trials");
  s->add_option("--manifest-base", o->manifest_base,
                "Folder of the manifest's trial files (overrides its \"base\"; for a data set kept elsewhere)")
      ->needs(mf);
  tr->excludes(mf);
  s->add_option("--map", o->map,
                "Column map of the trial: a JSON file or builtin:<name> (default: per format, docs/replay.md)")
      ->excludes(mf);
  s->add_option("--events", o->events, "Gait events: CSV (time_s,side,event) or C3D (default: found beside the trial)")
      ->excludes(mf);
  s->add_option("--event-labels", o->event_labels,
                "Event vocabulary (JSON: {\"foot_strike\": [...], \"foot_off\": [...]}) added to the built-in labels");
  s->add_option("--grf", o->grf, "Vertical GRF (.mot); default <id>_grf.mot beside <id>_ik.mot")->excludes(mf);
  s->add_option("--grf-map", o->grf_map, "Column map of the GRF file (default <id>_grf_map.json)")->excludes(mf);
  add_prosthetic_side_option(s, o->prosthetic_side,
                             "The replaced leg: left or right (also l, r; any case); the other leg's hip and knee "
                             "are the sound-side inputs, this leg's knee the ground truth (a manifest's "
                             "prosthetic_side wins)")
      ->capture_default_str();
  s->add_option("--scalar", o->scalar, "Scalar type of the controller: double or float (the Cortex-M4F build)")
      ->check(CLI::IsMember({"double", "float"}))
      ->capture_default_str();
  s->add_option("--velocity-cutoff", o->velocity_cutoff, "Low-pass (Hz) before differentiating angles (0: none)")
      ->check(finite_range(0, 1000, "Hz"))
      ->capture_default_str();
  s->add_option("--synth-load", o->synth_load, "Stance load (N) of a load signal synthesised from events")
      ->check(finite_range(0, 1e4, "N", true))
      ->capture_default_str();
  s->add_option("--reference-speed", o->reference_speed, "Walking speed of the trial (m/s), e.g. a treadmill's")
      ->check(finite_range(0, 5, "m/s", true));
  s->add_option("--out", o->out,
                "Run directory to write (with --manifest: a folder of run directories and the summary); refused if "
                "it exists, unless --force")
      ->required();
  s->add_flag("--force", o->force, kForceHelp);
  s->add_flag("--json", o->json, "Machine-readable summary on stdout");
  return [o]() -> int {
    if (o->trial.empty() && o->manifest.empty()) throw UsageError("replay: give --trial or --manifest");
    return o->manifest.empty() ? replay_single(*o) : replay_manifest(*o);
  };
});

}  // namespace
}  // namespace tandem::app
