// The command line's rules for files (docs/parameter_files.md "Naming files", docs/data_formats.md
// "Files"), end to end through the program:
//  - a relative path is the current directory's file, always (an edited copy of a preset in the
//    working directory is the one used); bundled presets and data are reached by preset:/data:
//    names, or under --data-dir; every run records the absolute path and hash of the files it read;
//  - nothing existing is replaced without --force, an output is never one of the inputs;
//  - exit codes: 0 success, 1 runtime error, 2 usage error, each failure with one line on stderr
//    naming the file or the option.
#ifdef TANDEM_CLI
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "apps/cli_run.hpp"
#include "io/temp_files.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/run_record.hpp"
#include "tandem/runtime/log.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using test::CliRun;
using test::count_lines;
// `tandem ARGS` run in `cwd` (the current directory matters here)
constexpr auto& run_in = test::run_cli_in;

void copy_preset(const test::TempDir& d, const std::string& rel) {
  fs::create_directories(fs::path(d.path(rel)).parent_path());
  fs::copy_file(test::repo_path(rel), d.path(rel), fs::copy_options::overwrite_existing);
}

const std::string kTrial = " --trial data:btk_plugingait/PiG_Motion3_FF_angles.csv";

TEST(CliInputs, AnEditedLocalCopyOfAPresetIsTheOneUsed) {
  // params/fsm/default_knee.json relative to the working directory: the build's source tree used to
  // win, and run.json recorded the user's path while the repository's file had been run
  test::TempDir d;
  copy_preset(d, "params/fsm/default_knee.json");
  json j = json::parse(test::slurp(d.path("params/fsm/default_knee.json")));
  j["name"] = "edited_copy";
  j["controller"]["torque_limit"] = 30;
  d.write("params/fsm/default_knee.json", j.dump(2));
  for (const std::string params : {"params/fsm/default_knee.json", "./params/fsm/default_knee.json"}) {
    const std::string out = params[0] == '.' ? "run_dot" : "run_plain";
    const CliRun r = run_in(d, "replay --params " + params + kTrial + " --out " + out);
    ASSERT_EQ(r.rc, 0) << r.err;
    const io::RunRecord rec = io::read_run(d.path(out));
    EXPECT_EQ(rec.params_name, "edited_copy");
    EXPECT_EQ(rec.params_hash, io::file_hash(d.path("params/fsm/default_knee.json")));
    EXPECT_NE(rec.params_hash, io::file_hash(test::repo_path("params/fsm/default_knee.json")));
    EXPECT_EQ(fs::path(rec.params_path), fs::canonical(d.path("params/fsm/default_knee.json")));
    EXPECT_LE(rec.column("torque_nm").cwiseAbs().maxCoeff(), 30.0 + 1e-9);
  }
  // the bundled preset by its explicit name
  const CliRun b = run_in(d, "replay --params preset:fsm/default_knee" + kTrial + " --out run_bundled");
  ASSERT_EQ(b.rc, 0) << b.err;
  EXPECT_EQ(io::read_run(d.path("run_bundled")).params_name, "default_knee");
}

TEST(CliInputs, EveryRunRecordsTheAbsolutePathAndHashOfEachFileItRead) {
  test::TempDir d;
  ASSERT_EQ(run_in(d, "replay --params preset:mlcm/lv2024_subject1 --trial data:schreiber2019_subset/2014001_C4_05_ik.mot "
                      "--out rep").rc, 0);
  const io::RunRecord r = io::read_run(d.path("rep"));
  std::map<std::string, std::string> by_role;
  for (const io::UsedFile& u : r.files) {
    EXPECT_TRUE(fs::path(u.path).is_absolute()) << u.path;
    EXPECT_EQ(u.hash, io::file_hash(u.path)) << u.path;
    by_role[u.role] = u.path;
  }
  EXPECT_EQ(fs::path(by_role["params"]), fs::canonical(test::repo_path("params/mlcm/lv2024_subject1.json")));
  EXPECT_EQ(fs::path(by_role["trial"]), fs::canonical(test::repo_path("data/schreiber2019_subset/2014001_C4_05_ik.mot")));
  // found beside the IK file: the C3D events, the GRF and its map
  EXPECT_EQ(fs::path(by_role["grf"]).filename(), "2014001_C4_05_grf.mot");
  EXPECT_EQ(fs::path(by_role["grf_map"]).filename(), "2014001_C4_05_grf_map.json");
  // sim: the parameter file, the supervisor and the scenario's recording
  ASSERT_EQ(run_in(d, "sim --controller fsm --scenario recorded --supervisor preset:supervisor/lv2024_knee --out sim").rc, 0);
  const io::RunRecord s = io::read_run(d.path("sim"));
  std::set<std::string> roles;
  for (const io::UsedFile& u : s.files) roles.insert(u.role + ":" + fs::path(u.path).filename().string());
  EXPECT_TRUE(roles.count("params:default_knee.json")) << s.files.size();
  EXPECT_TRUE(roles.count("supervisor:lv2024_knee.json"));
  EXPECT_TRUE(roles.count("scenario:PiG_Motion3_FF_angles.csv"));
  EXPECT_TRUE(roles.count("scenario:PiG_Motion3_FF_events.csv"));
}

TEST(CliInputs, DataDirOverridesWhereBundledNamesResolve) {
  test::TempDir d;
  copy_preset(d, "params/fsm/default_knee.json");
  json j = json::parse(test::slurp(d.path("params/fsm/default_knee.json")));
  j["name"] = "from_data_dir";
  d.write("params/fsm/default_knee.json", j.dump(2));
  fs::create_directories(d.path("data/btk_plugingait"));
  for (const char* f : {"PiG_Motion3_FF_angles.csv", "PiG_Motion3_FF_events.csv"})
    fs::copy_file(test::repo_path(std::string("data/btk_plugingait/") + f), d.path(std::string("data/btk_plugingait/") + f));
  const CliRun r = run_in(d, "--data-dir " + d.path("") + " replay --params preset:fsm/default_knee" + kTrial + " --out a");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(io::read_run(d.path("a")).params_name, "from_data_dir");
  // after the subcommand too
  ASSERT_EQ(run_in(d, "replay --params preset:fsm/default_knee" + kTrial + " --out b --data-dir " + d.path("")).rc, 0);
  EXPECT_EQ(io::read_run(d.path("b")).params_name, "from_data_dir");
  const CliRun bad = run_in(d, "replay --params preset:fsm/none" + kTrial + " --out c");
  EXPECT_EQ(bad.rc, 2);
  EXPECT_EQ(count_lines(bad.err), 1) << bad.err;
  EXPECT_NE(bad.err.find("no such bundled preset"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("clme/vallery2009_level"), std::string::npos) << "the message lists the presets: " << bad.err;
}

TEST(CliInputs, RunDirectoriesAndReportsAreNotReplacedWithoutForce) {
  test::TempDir d;
  const std::string rep = "replay --params preset:fsm/default_knee" + kTrial + " --out run";
  ASSERT_EQ(run_in(d, rep).rc, 0);
  const std::string before = test::slurp(d.path("run/run.json"));
  const CliRun again = run_in(d, rep);
  EXPECT_EQ(again.rc, 1);
  EXPECT_EQ(count_lines(again.err), 1) << again.err;
  EXPECT_NE(again.err.find("exists (give --force to replace it)"), std::string::npos) << again.err;
  EXPECT_EQ(test::slurp(d.path("run/run.json")), before);
  EXPECT_EQ(run_in(d, rep + " --force").rc, 0);
  // sim --out and report --out likewise
  ASSERT_EQ(run_in(d, "sim --controller fsm --scenario recorded --out sim").rc, 0);
  EXPECT_EQ(run_in(d, "sim --controller fsm --scenario recorded --out sim").rc, 1);
  EXPECT_EQ(run_in(d, "sim --controller fsm --scenario recorded --out sim --force").rc, 0);
  ASSERT_EQ(run_in(d, "report run sim --out rpt --format svg").rc, 0);
  EXPECT_EQ(run_in(d, "report run sim --out rpt --format svg").rc, 1);
  EXPECT_EQ(run_in(d, "report run sim --out rpt --format svg --force").rc, 0);
  EXPECT_TRUE(fs::exists(d.path("rpt/index.html")));
  // the report lists the files each run read, absolute, with their hashes
  const std::string html = test::slurp(d.path("rpt/index.html"));
  EXPECT_NE(html.find(fs::canonical(test::repo_path("params/fsm/default_knee.json")).string()), std::string::npos);
  EXPECT_NE(html.find(io::file_hash(test::repo_path("data/btk_plugingait/PiG_Motion3_FF_events.csv"))), std::string::npos);
  // --force never removes a folder tandem did not write
  fs::create_directories(d.path("mine"));
  d.write("mine/notes.txt", "keep");
  const CliRun f = run_in(d, "replay --params preset:fsm/default_knee" + kTrial + " --out mine --force");
  EXPECT_EQ(f.rc, 1);
  EXPECT_NE(f.err.find("holds no run.json"), std::string::npos) << f.err;
  EXPECT_EQ(test::slurp(d.path("mine/notes.txt")), "keep");
  // a report over its own output folder
  const CliRun self = run_in(d, "report run --out run --force");
  EXPECT_EQ(self.rc, 2) << self.err;
  EXPECT_NE(self.err.find("same file"), std::string::npos) << self.err;
}

TEST(CliInputs, FitNeverOverwritesItsTemplateOrAnExistingFile) {
  test::TempDir d;
  copy_preset(d, "params/clme/vallery2009_level.json");
  const std::string t = "params/clme/vallery2009_level.json";
  const std::string before = test::slurp(d.path(t));
  const std::string fit = "fit clme --manifest data:schreiber2019_subset/manifest.json --prosthetic-side right --no-cv";
  // --output T --template T used to overwrite the template with the fit
  const CliRun same = run_in(d, fit + " --template " + t + " --output " + t + " --force");
  EXPECT_EQ(same.rc, 2);
  EXPECT_EQ(count_lines(same.err), 1) << same.err;
  EXPECT_NE(same.err.find("same file"), std::string::npos) << same.err;
  EXPECT_EQ(test::slurp(d.path(t)), before);
  // through a symlink too
  fs::create_symlink(d.path(t), d.path("link.json"));
  EXPECT_EQ(run_in(d, fit + " --template " + t + " --output link.json --force").rc, 2);
  EXPECT_EQ(test::slurp(d.path(t)), before);
  // an existing output: refused without --force, before any work
  d.write("out.json", "mine");
  const CliRun ex = run_in(d, fit + " --template " + t + " --output out.json");
  EXPECT_EQ(ex.rc, 1);
  EXPECT_NE(ex.err.find("out.json: exists"), std::string::npos) << ex.err;
  EXPECT_EQ(test::slurp(d.path("out.json")), "mine");
  ASSERT_EQ(run_in(d, fit + " --template " + t + " --output out.json --force").rc, 0);
  const io::LoadedClme<double> got = io::load_clme<double>(d.path("out.json"));
  // the fitted file's source names the template it used, absolute, with its hash
  EXPECT_NE(got.info.source.find(fs::canonical(d.path(t)).string()), std::string::npos) << got.info.source;
  EXPECT_NE(got.info.source.find(io::file_hash(d.path(t))), std::string::npos) << got.info.source;
  // fit mlcm: --output equal to --template
  copy_preset(d, "params/mlcm/lv2024_subject1.json");
  const CliRun m = run_in(d, "fit mlcm --c3d data:schreiber2019_subset/2014001_C4_05.c3d --hip-angle-def thigh_inclination "
                             "--template params/mlcm/lv2024_subject1.json --output params/mlcm/lv2024_subject1.json --force");
  EXPECT_EQ(m.rc, 2) << m.err;
}

TEST(CliInputs, RunLogNeverReplacesTheRecordingItReplays) {
  test::TempDir d;
  const std::string sim = "run --params preset:fsm/default_knee --rate 100 --duration 0.5 --virtual-clock --no-rt";
  ASSERT_EQ(run_in(d, sim + " --log rec.tlog").rc, 0);
  const std::string before = test::slurp(d.path("rec.tlog"));
  // `run --log X --input X` used to truncate the recording while replaying it
  const CliRun r = run_in(d, "run --params preset:fsm/default_knee --backend replay --input rec.tlog --virtual-clock "
                             "--no-rt --log rec.tlog --force");
  EXPECT_EQ(r.rc, 2);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--log rec.tlog and --input rec.tlog are the same file"), std::string::npos) << r.err;
  EXPECT_EQ(test::slurp(d.path("rec.tlog")), before);
  fs::create_hard_link(d.path("rec.tlog"), d.path("alias.tlog"));
  EXPECT_EQ(run_in(d, "run --params preset:fsm/default_knee --backend replay --input rec.tlog --virtual-clock --no-rt "
                      "--log alias.tlog --force").rc,
            2);
  EXPECT_EQ(test::slurp(d.path("rec.tlog")), before);
  // an existing log: refused without --force
  const CliRun ex = run_in(d, sim + " --log rec.tlog");
  EXPECT_EQ(ex.rc, 1);
  EXPECT_NE(ex.err.find("rec.tlog: exists"), std::string::npos) << ex.err;
  EXPECT_EQ(test::slurp(d.path("rec.tlog")), before);
  // the replay into another file works and reproduces the log
  const CliRun ok = run_in(d, "run --params preset:fsm/default_knee --backend replay --input rec.tlog --virtual-clock "
                              "--no-rt --log replayed.tlog --json");
  ASSERT_EQ(ok.rc, 0) << ok.err;
  EXPECT_EQ(runtime::read_log(d.path("replayed.tlog")).records.size(), runtime::read_log(d.path("rec.tlog")).records.size());
  const json j = json::parse(ok.out);
  ASSERT_TRUE(j.contains("files"));
  EXPECT_EQ(j["files"][1]["role"], "input");
  EXPECT_EQ(j["files"][1]["hash"], io::file_hash(d.path("rec.tlog")));
}

TEST(CliInputs, ImplausibleOptionValuesAreUsageErrors) {
  test::TempDir d;
  // sim --rate 0 / -100 / nan used the default rate while the record said nan
  for (const char* rate : {"0", "-100", "nan", "1e300", "5"}) {
    const CliRun r = run_in(d, std::string("sim --controller fsm --scenario recorded --out s --rate ") + rate);
    EXPECT_EQ(r.rc, 2) << rate << ": " << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("--rate"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(d.path("s")));
  }
  for (const char* opt : {"--synth-load -700", "--synth-load nan", "--reference-speed -1", "--velocity-cutoff -3"}) {
    const CliRun r = run_in(d, "replay --params preset:fsm/default_knee" + kTrial + " --out r " + opt);
    EXPECT_EQ(r.rc, 2) << opt << ": " << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
  }
  const CliRun bm = run_in(d, "sim --controller fsm --scenario recorded --out s --body-mass -75");
  EXPECT_EQ(bm.rc, 2) << bm.err;
  const CliRun fault = run_in(d, "sim --controller fsm --scenario recorded --out s --fault bias:knee@1-2=1e308");
  EXPECT_EQ(fault.rc, 2) << fault.err;
  EXPECT_NE(fault.err.find("[-360, 360] deg"), std::string::npos) << fault.err;
}

TEST(CliInputs, AnImplausibleRecordingIsNamedWithItsLineNotLater) {
  // a cell of -1e308 deg: the replay failed later as "replay inputs: sound_hip_accel", the simulation
  // drove the plant to NaN and exited 2 with nothing on stderr
  test::TempDir d;
  std::string csv = test::slurp(test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv"));
  const std::size_t l3 = csv.find('\n', csv.find('\n', csv.find('\n') + 1) + 1) + 1;  // the 4th line
  const std::size_t c1 = csv.find(',', l3);
  csv.replace(c1 + 1, csv.find(',', c1 + 1) - c1 - 1, "-1e308");
  d.write("bad_angles.csv", csv);
  fs::copy_file(test::repo_path("data/btk_plugingait/PiG_Motion3_FF_events.csv"), d.path("bad_events.csv"));
  const CliRun r = run_in(d, "replay --params preset:clme/vallery2009_level --trial bad_angles.csv --out r");
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("bad_angles.csv:4"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("outside the plausible angle range"), std::string::npos) << r.err;
  const CliRun s = run_in(d, "sim --controller clme --scenario bad_angles.csv --out s");
  EXPECT_EQ(s.rc, 1);
  EXPECT_EQ(count_lines(s.err), 1) << s.err;
  EXPECT_NE(s.err.find("bad_angles.csv:4"), std::string::npos) << s.err;
  EXPECT_NE(s.err.find("[-360, 360] deg"), std::string::npos) << s.err;
}

// One usage error, one runtime error and one success per subcommand: exit 2, 1, 0, one stderr line.
TEST(CliInputs, ExitCodesAndOneLineOnStderrForEverySubcommand) {
  test::TempDir d;
  ASSERT_EQ(run_in(d, "replay --params preset:fsm/default_knee" + kTrial + " --out ok_run").rc, 0);
  struct Case {
    std::string args;
    int rc;
    std::string says;  // on stderr ("" for success)
  };
  const std::vector<Case> cases = {
      {"--no-such-option", 2, "usage error"},
      {"frobnicate", 2, "usage error"},
      {"demo --level x", 2, "--level"},
      {"demo --params missing.json --out dm", 1, "missing.json: cannot open file"},
      {"fit clme --prosthetic-side right", 2, "give --manifest or --trial"},
      {"fit clme --manifest missing.json --prosthetic-side right", 1, "missing.json: cannot open file"},
      {"fit mlcm --input a.csv --c3d b.c3d", 2, "usage error"},
      {"fit mlcm --c3d missing.c3d --hip-angle-def hip_joint", 1, "missing.c3d: cannot open file"},
      {"replay --params preset:fsm/default_knee --out r0", 2, "give --trial or --manifest"},
      {"replay --params preset:fsm/default_knee --trial x.csv --manifest m.json --out r0", 2, "excludes"},
      {"replay --params missing.json --trial x.csv --out r1", 1, "missing.json: cannot open file"},
      {"report ok_run", 2, "--out is required"},
      {"report no_run --out rp", 1, "no_run/run.json: cannot open file"},
      {"run --params preset:fsm/default_knee --backend hardware", 2, "--backend"},
      {"run --params missing.json --duration 0.1 --virtual-clock", 1, "missing.json: cannot open file"},
      {"sim --controller fsm --level 3 --out s1", 2, "--level must be 1 or 2"},
      {"sim --params missing.json --out s2", 1, "missing.json: cannot open file"},
      {"replay --params preset:fsm/default_knee" + kTrial + " --out ok_run2", 0, ""},
      {"run --params preset:fsm/default_knee --rate 100 --duration 0.2 --virtual-clock --no-rt", 0, ""},
      {"sim --controller fsm --scenario recorded --out s3", 0, ""},
      {"report ok_run --out rp2 --format svg", 0, ""},
      {"--version", 0, ""},
      {"fit --help", 0, ""},
  };
  for (const Case& c : cases) {
    const CliRun r = run_in(d, c.args);
    EXPECT_EQ(r.rc, c.rc) << c.args << "\nstderr: " << r.err;
    if (c.rc == 0) continue;
    EXPECT_EQ(count_lines(r.err), 1) << c.args << ": one line on stderr, got:\n" << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(r.err.rfind(c.rc == 2 ? "tandem: usage error: " : "tandem: error: ", 0), 0u) << c.args << ": " << r.err;
  }
}

}  // namespace
}  // namespace tandem
#endif
