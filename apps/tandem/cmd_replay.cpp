// `tandem replay`: a controller with its parameter file over a recorded trial, sample by sample through
// its real step() (docs/replay.md). Writes a run directory (io::RunRecord: run.json + timeseries.csv)
// that `tandem report` renders. The engine is tandem::eval (replay.hpp, replay_trial.hpp); this file
// only parses options and prints.
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "tandem/eval/replay_trial.hpp"

namespace tandem::app {
namespace {

struct ReplayOptions {
  std::string controller;  // "" = from the params file
  std::string params, trial, map, events, grf, grf_map, out;
  std::string sound_side = "r";
  std::string scalar = "double";
  double velocity_cutoff = 0, synth_load = 700, reference_speed = std::nan("");
  bool json = false;
  bool force = false;
};

template <typename S>
io::RunRecord run(const ReplayOptions& o) {
  const std::string params = resolve_input(o.params);
  eval::ReplayTrialOptions to;
  to.trial = resolve_input(o.trial);
  to.map = resolve_input(o.map);
  to.events = resolve_input(o.events);
  to.grf = resolve_input(o.grf);
  to.grf_map = resolve_input(o.grf_map);
  refuse_output_is_input("--out", o.out,
                         {{"--params", params}, {"--trial", to.trial}, {"--map", to.map}, {"--events", to.events},
                          {"--grf", to.grf}, {"--grf-map", to.grf_map}});
  const io::Overwrite ow = o.force ? io::Overwrite::kReplace : io::Overwrite::kRefuse;
  io::check_output_free(o.out, ow);  // before the work
  eval::ReplayController<S> rc = eval::load_replay_controller<S>(params, o.controller);
  to.sound_side = (o.sound_side == "l" || o.sound_side == "L") ? 'L' : 'R';
  to.hip_angle_def = rc.info.hip_angle_def;
  to.velocity_cutoff_hz = o.velocity_cutoff;
  to.synth_load_n = o.synth_load;
  to.reference_speed = o.reference_speed;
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
  io::write_run(o.out, r, ow);
  return r;
}

int replay_cmd(const ReplayOptions& o) {
  const io::RunRecord r = o.scalar == "float" ? run<float>(o) : run<double>(o);
  if (o.json) {
    nlohmann::json j;
    j["out"] = o.out;
    j["controller"] = r.controller;
    j["params"] = {{"path", r.params_path}, {"name", r.params_name}, {"hash", r.params_hash}};
    j["input"] = r.input;
    for (const auto& u : r.files) j["files"].push_back({{"role", u.role}, {"path", u.path}, {"hash", u.hash}});
    j["rows"] = r.series.rows();
    nlohmann::json m = nlohmann::json::object();
    for (const auto& [k, v] : r.metrics) m[k] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
    j["metrics"] = m;
    j["notes"] = r.notes;
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("tandem replay: %s (%s, hash %s) over %s: %lld samples -> %s\n", r.controller.c_str(),
              r.params_name.c_str(), r.params_hash.c_str(), r.input.c_str(), static_cast<long long>(r.series.rows()),
              o.out.c_str());
  for (const auto& [k, v] : r.metrics) std::printf("  %-34s %12.4f\n", k.c_str(), v);
  for (const auto& n : r.notes) std::printf("  note: %s\n", n.c_str());
  return 0;
}

const RegisterCommand reg("replay", [](CLI::App& app) -> std::function<int()> {
  auto o = std::make_shared<ReplayOptions>();
  CLI::App* s = app.add_subcommand("replay", "Replay a controller over a recorded trial (open loop) and write a run directory");
  s->add_option("--controller", o->controller, "clme, mlcm, fsm or phase (default: the params file's \"method\")")
      ->check(CLI::IsMember({"clme", "mlcm", "fsm", "phase"}));
  s->add_option("--params", o->params, "Controller parameter file, or preset:<method>/<name> (bundled)")->required();
  s->add_option("--trial", o->trial,
                "Recorded trial: angle CSV, OpenSim IK .mot/.sto, or Plug-in-Gait C3D (data:<path> for bundled data)")
      ->required();
  s->add_option("--map", o->map, "Column map (JSON) of the trial (default: per format, docs/replay.md)");
  s->add_option("--events", o->events, "Gait events: CSV (time_s,side,event) or C3D (default: found beside the trial)");
  s->add_option("--grf", o->grf, "Vertical GRF (.mot); default <id>_grf.mot beside <id>_ik.mot");
  s->add_option("--grf-map", o->grf_map, "Column map of the GRF file (default <id>_grf_map.json)");
  s->add_option("--sound-side", o->sound_side, "The sound leg (l or r); the other is the prosthetic side")
      ->check(CLI::IsMember({"l", "r", "L", "R"}))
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
  s->add_option("--out", o->out, "Run directory to write (refused if it exists, unless --force)")->required();
  s->add_flag("--force", o->force, kForceHelp);
  s->add_flag("--json", o->json, "Machine-readable summary on stdout");
  return [o] { return replay_cmd(*o); };
});

}  // namespace
}  // namespace tandem::app
