// eval::run_clme_fit_job (the job of `tandem fit clme`): the same fit and leave-one-subject-out
// scores as the library functions called by hand on the bundled manifest, trial files with one
// subject for all (nothing to cross-validate) and the written file read back, the options the
// program refuses refused by the job too (io::OptionError naming the option), and an output refused
// before any trial is read.
#include "tandem/eval/clme_job.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "io/temp_files.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/manifest.hpp"
#include "tandem/io/params.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

eval::ClmeFitJob bundled_manifest() {
  eval::ClmeFitJob job;
  job.manifest = "data:schreiber2019_subset/manifest.json";
  job.data_root = TANDEM_SOURCE_DIR;
  return job;
}

TEST(ClmeFitJob, ManifestFitAndCrossValidationAsTheLibraryFunctionsGiveThem) {
  eval::ClmeFitJob job = bundled_manifest();
  job.prosthetic_side = "both";
  std::vector<std::string> stages;
  job.progress = [&](const std::string& stage, std::size_t done, std::size_t total) {
    if (done == total) stages.push_back(stage + " " + std::to_string(total));
  };
  const eval::ClmeFitJobResult r = eval::run_clme_fit_job(job);

  // by hand: every trial of the manifest in both directions, the bundled template
  const io::TrialManifest man = io::read_trial_manifest(test::repo_path("data/schreiber2019_subset/manifest.json"));
  std::vector<fit::ClmeTrialData> data;
  for (const io::TrialSpec& s : man.trials)
    for (auto& d : eval::clme_trial_data(io::read_gait_trial(s.file, io::resolve_column_map(s.map)), s.subject, s.name,
                                         eval::ProstheticSide::kBoth, 0.0))
      data.push_back(std::move(d));
  const io::LoadedClme<double> base = io::load_clme<double>(test::repo_path("params/clme/vallery2009_level.json"));
  const eval::ClmeTrainingResult t = eval::train_clme(data, base.params);

  ASSERT_EQ(man.trials.size(), 8u);
  EXPECT_EQ(r.trials, 8u);
  EXPECT_EQ(r.directions, 16u);  // both sides
  EXPECT_EQ(r.prosthetic_side, "both");
  EXPECT_EQ(r.activity, "level");  // the manifest's
  EXPECT_EQ(r.training.subjects, t.subjects);
  EXPECT_EQ(r.training.fit.samples, t.fit.samples);
  for (int i = 0; i < 2; ++i)
    for (int c = 0; c < 4; ++c) EXPECT_EQ(r.training.params.mapping.K(i, c), t.params.mapping.K(i, c)) << i << c;
  EXPECT_EQ(r.training.in_sample_kalman.rmse_angle_deg, t.in_sample_kalman.rmse_angle_deg);
  ASSERT_TRUE(r.training.cross_validated);
  EXPECT_EQ(r.training.cv_kalman.rmse_angle_deg, t.cv_kalman.rmse_angle_deg);
  EXPECT_EQ(r.training.cv_raw.rmse_velocity_degps, t.cv_raw.rmse_velocity_degps);
  // held out, the regression predicts worse than on its own training data
  EXPECT_GT(r.training.cv_raw.rmse_angle_deg, r.training.in_sample_raw.rmse_angle_deg);
  EXPECT_EQ(stages, (std::vector<std::string>{"reading trials 8", "leave-one-subject-out 5"}));
  EXPECT_EQ(r.source.rfind("tandem fit clme (BLUE, Vallery et al. Eq. 2-6; R from the regression residuals) on 8 trials "
                           "(data:schreiber2019_subset/manifest.json) of subjects 2014001,",
                           0),
            0u);
  EXPECT_NE(r.source.find("; prosthetic side both; velocities by central differences; untrained"), std::string::npos);

  const nlohmann::json j = r.to_json();
  EXPECT_EQ(j["template"], "preset:clme/vallery2009_level");
  EXPECT_TRUE(j["output"].is_null());
  EXPECT_EQ(j["directions"], 16);
  EXPECT_EQ(j["K"][1][0].get<double>(), t.params.mapping.K(1, 0));
  EXPECT_EQ(j["cross_validation"]["kalman"]["rmse_angle_deg"].get<double>(), t.cv_kalman.rmse_angle_deg);
  EXPECT_EQ(j["in_sample"]["trials"].size(), 16u);
  EXPECT_EQ(j["cross_validation"]["scheme"], "leave-one-subject-out");
}

TEST(ClmeFitJob, TrialFilesOfOneSubjectAndTheWrittenFile) {
  test::TempDir dir;
  eval::ClmeFitJob job;
  job.data_root = TANDEM_SOURCE_DIR;
  job.trials = {"data:schreiber2019_subset/2014001_C4_05_ik.mot", "data:schreiber2019_subset/2014004_C4_02_ik.mot"};
  job.subjects = {"S"};  // one for both
  job.maps = {"builtin:opensim_ik:+1"};
  job.prosthetic_side = "left";
  job.activity = "stair_ascent";
  job.process_noise_deg = 2e4;
  job.output = dir.path("fit.json");
  job.name = "one_subject";
  const eval::ClmeFitJobResult r = eval::run_clme_fit_job(job);
  EXPECT_EQ(r.directions, 2u);
  EXPECT_FALSE(r.training.cross_validated);  // one subject
  EXPECT_TRUE(r.to_json()["cross_validation"].is_null());
  ASSERT_EQ(r.training.in_sample_trials.size(), 2u);
  EXPECT_EQ(r.training.in_sample_trials[1].name, "2014004_C4_02_ik.mot (knee l from r)");  // the file name, the direction
  EXPECT_EQ(r.training.in_sample_trials[1].subject, "S");
  EXPECT_NE(r.source.find("on 2 trials (--trial) of subjects S; prosthetic side left;"), std::string::npos);

  const io::LoadedClme<double> written = io::load_clme<double>(job.output);
  EXPECT_EQ(written.info.name, "one_subject");
  EXPECT_EQ(written.info.activity, "stair_ascent");
  EXPECT_EQ(written.info.source, r.source);
  EXPECT_EQ(written.info.prosthetic_side, io::Side::kLeft);
  // q given in deg^2/s^3, stored in SI
  EXPECT_NEAR(written.params.kalman[0].process_noise, 2e4 * (kPi<double> / 180) * (kPi<double> / 180), 1e-9);
  EXPECT_NEAR(written.params.mapping.K(0, 1), r.training.params.mapping.K(0, 1), 1e-9);
}

TEST(ClmeFitJob, RefusesTheOptionsTheProgramRefuses) {
  const auto refused = [](const eval::ClmeFitJob& job, const std::string& what) {
    try {
      (void)eval::run_clme_fit_job(job);
      ADD_FAILURE() << "accepted, expected: " << what;
    } catch (const io::OptionError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  refused(eval::ClmeFitJob{}, "fit clme: give --manifest or --trial");
  eval::ClmeFitJob j = bundled_manifest();
  j.subjects = {"a"};
  refused(j, "--subject and --map go with --trial; a manifest names them per trial");
  j = bundled_manifest();
  j.trials = {"a.mot"};
  refused(j, "--manifest excludes --trial");
  j = bundled_manifest();
  j.prosthetic_side = "middle";
  refused(j, "fit clme: --prosthetic-side: ");
  j = bundled_manifest();
  j.activity = "Stairs";
  refused(j, "activity: expected a label such as level");
  j = bundled_manifest();
  j.process_noise_deg = -1;
  refused(j, "--process-noise: expected");
  j = bundled_manifest();
  j.template_file = "preset:clme/none";
  refused(j, "preset:clme/none: no such bundled preset");
  eval::ClmeFitJob t;
  t.trials = {"a.mot", "b.mot"};
  t.subjects = {"A", "B", "C"};
  t.maps = {"builtin:opensim_ik:+1"};
  refused(t, "give one --subject per --trial (2 trials, 3 subjects), or one for all");
  t.subjects = {"A"};
  t.maps = {"m1", "m2", "m3"};
  refused(t, "give one --map for all trials or one per --trial");
}

TEST(ClmeFitJob, RefusesAnExistingOutputBeforeReadingAnyTrial) {
  test::TempDir dir;
  const std::string out = dir.write("keep.json", "old");
  eval::ClmeFitJob job;
  job.data_root = TANDEM_SOURCE_DIR;
  job.trials = {dir.path("missing.mot")};  // would fail as "cannot open" if it were read
  job.subjects = {"S"};
  job.maps = {"builtin:opensim_ik:+1"};
  job.output = out;
  try {
    (void)eval::run_clme_fit_job(job);
    ADD_FAILURE() << "accepted an existing output";
  } catch (const io::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("exists (give --force"), std::string::npos) << e.what();
  }
  EXPECT_EQ(test::slurp(out), "old");
  job = bundled_manifest();
  job.output = test::repo_path("data/schreiber2019_subset/manifest.json");  // an input
  job.force = true;
  EXPECT_THROW((void)eval::run_clme_fit_job(job), io::OptionError);
}

}  // namespace
}  // namespace tandem
