// eval::run_phase_fit_job (the job of `tandem fit phase` and tandem.fit_phase): the same fit and
// cross-validation as the library functions called by hand on the same trials, the options the
// program's parser guards refused by the job too (io::OptionError naming the option), an output
// refused before any trial is read, and --subject giving the folds.
#include "tandem/eval/phase_job.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "io/temp_files.hpp"
#include "tandem/eval/replay_trial.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/markers.hpp"
#include "tandem/io/params_phase.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

const char* const kFiles[] = {"2014001_C4_05.c3d", "2014004_C4_02.c3d"};

eval::PhaseFitJob two_subjects() {
  eval::PhaseFitJob job;
  for (const char* f : kFiles) job.c3d.push_back(std::string("data:schreiber2019_subset/") + f);
  job.data_root = TANDEM_SOURCE_DIR;
  return job;
}

TEST(PhaseFitJob, FitsAndCrossValidatesAsTheLibraryFunctionsDo) {
  eval::PhaseFitJob job = two_subjects();
  job.cv = true;
  std::vector<std::string> stages;
  job.progress = [&](const std::string& stage, std::size_t done, std::size_t total) {
    stages.push_back(stage + " " + std::to_string(done) + "/" + std::to_string(total));
  };
  const eval::PhaseFitJobResult r = eval::run_phase_fit_job(job);

  // by hand: each file once per prosthetic side, keyed by subject, the bundled template
  std::vector<eval::ReplayInputs> trials;
  std::vector<std::string> keys;
  for (const char* f : kFiles) {
    const io::C3dFile c3d = io::read_c3d(test::repo_path(std::string("data/schreiber2019_subset/") + f));
    const fit::SagittalKinematics k = io::sagittal_from_markers(c3d);
    for (char ps : {'L', 'R'}) {
      eval::ReplayTrialOptions o;
      o.sound_side = ps == 'L' ? 'R' : 'L';
      o.hip_angle_def = io::HipAngleDef::kThighInclination;
      trials.push_back(eval::replay_inputs_from_c3d_markers(c3d, k, o));
      keys.push_back(std::string(f).substr(0, 7));
    }
  }
  const PhaseParams<double> base = io::load_phase<double>(test::repo_path("params/phase/schreiber2019.json")).params;
  const eval::PhaseFit fit = eval::fit_phase(trials, base);
  const eval::PhaseLosoResult cv = eval::loso_phase(trials, keys, base);

  EXPECT_EQ(r.trial_sides, 4u);
  EXPECT_EQ(r.fit.report.strides, fit.report.strides);
  EXPECT_EQ(r.fit.params.portrait.thigh_center, fit.params.portrait.thigh_center);
  EXPECT_EQ(r.fit.params.load.heel_strike_phase, fit.params.load.heel_strike_phase);
  EXPECT_EQ(r.fit.report.knee_rmse_deg, fit.report.knee_rmse_deg);
  ASSERT_TRUE(r.cross_validated);
  ASSERT_EQ(r.cross_validation.subjects.size(), 2u);
  EXPECT_EQ(r.cross_validation.subjects[0].subject, "2014001");
  EXPECT_EQ(r.cross_validation.mean_rmse_angle_deg, cv.mean_rmse_angle_deg);
  EXPECT_EQ(r.in_sample_trials.size(), 4u);
  EXPECT_EQ(r.in_sample.samples, r.in_sample_trials[0].scores.samples + r.in_sample_trials[1].scores.samples +
                                     r.in_sample_trials[2].scores.samples + r.in_sample_trials[3].scores.samples);
  EXPECT_EQ(r.in_sample_trials[1].source, test::repo_path("data/schreiber2019_subset/2014001_C4_05.c3d") + " (prosthetic R)");
  EXPECT_EQ(r.load_cell, "load cell heel strikes and toe offs");
  EXPECT_NE(r.source.find("of subjects 2014001,2014004 (prosthetic side both, thigh_inclination"), std::string::npos);

  const nlohmann::json j = r.to_json();
  EXPECT_EQ(j["c3d"], nlohmann::json(job.c3d));  // the names as given
  EXPECT_EQ(j["template"], "preset:phase/schreiber2019");
  EXPECT_TRUE(j["output"].is_null());
  EXPECT_EQ(j["cross_validation"]["mean_rmse_angle_deg"].get<double>(), cv.mean_rmse_angle_deg);
  EXPECT_EQ(j["fit"]["strides"].get<std::size_t>(), fit.report.strides);
  EXPECT_EQ(stages, (std::vector<std::string>{"reading trials 1/2", "reading trials 2/2", "leave-one-subject-out 1/2",
                                              "leave-one-subject-out 2/2"}));
}

TEST(PhaseFitJob, RefusesTheOptionsTheProgramsParserGuards) {
  const auto refused = [](const eval::PhaseFitJob& job, const std::string& what) {
    try {
      (void)eval::run_phase_fit_job(job);
      ADD_FAILURE() << "accepted, expected: " << what;
    } catch (const io::OptionError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  refused(eval::PhaseFitJob{}, "fit phase: give --c3d or --trial files");
  eval::PhaseFitJob j = two_subjects();
  j.cv_by = "trial";
  refused(j, "--cv-by: expected subject or file, got \"trial\"");
  j = two_subjects();
  j.harmonics = kPhaseMaxHarmonics + 1;
  refused(j, "--harmonics: expected 1..8, got 9");
  j = two_subjects();
  j.hip_angle_def = "thigh";
  refused(j, "--hip-angle-def: expected hip_joint or thigh_inclination, got \"thigh\"");
  j = two_subjects();
  j.prosthetic_side = "middle";
  refused(j, "--prosthetic-side: prosthetic side: expected");
  j = two_subjects();
  j.template_file = "preset:phase/none";
  refused(j, "preset:phase/none: no such bundled preset");
  j = two_subjects();
  j.trials = {"a.mot"};
  j.subjects = {"A", "B"};
  refused(j, "give one --subject per --trial (1 trials, 2 subjects)");
}

TEST(PhaseFitJob, RefusesAnExistingOutputBeforeReadingAnyTrial) {
  test::TempDir dir;
  const std::string out = dir.write("keep.json", "old");
  eval::PhaseFitJob job = two_subjects();
  job.trials = {dir.path("missing.mot")};  // would fail if it were read
  job.output = out;
  EXPECT_THROW((void)eval::run_phase_fit_job(job), io::DataError);
  EXPECT_EQ(test::slurp(out), "old");
  job.output = test::repo_path("data/schreiber2019_subset/2014001_C4_05.c3d");  // an input
  job.force = true;
  EXPECT_THROW((void)eval::run_phase_fit_job(job), io::OptionError);
}

TEST(PhaseFitJob, OneSubjectForAllTrialsLeavesNothingToCrossValidate) {
  eval::PhaseFitJob job;
  job.data_root = TANDEM_SOURCE_DIR;
  job.trials = {"data:schreiber2019_subset/2014001_C4_05_ik.mot", "data:schreiber2019_subset/2014004_C4_02_ik.mot"};
  job.cv = true;
  job.subjects = {"S"};  // one for both files, each used once per side
  const eval::PhaseFitJobResult one = eval::run_phase_fit_job(job);
  EXPECT_FALSE(one.cross_validated);
  ASSERT_FALSE(one.notes.empty());
  EXPECT_EQ(one.notes.back(), "--cv: one subject only, no cross-validation");
  EXPECT_TRUE(one.to_json()["cross_validation"].is_null());
  ASSERT_EQ(one.in_sample_trials.size(), 4u);
  EXPECT_EQ(one.in_sample_trials[3].subject, "S");
  job.cv_by = "file";  // the same trials, one fold per file
  const eval::PhaseFitJobResult by_file = eval::run_phase_fit_job(job);
  ASSERT_TRUE(by_file.cross_validated);
  EXPECT_EQ(by_file.cross_validation.subjects.size(), 2u);
  EXPECT_EQ(by_file.cross_validation.subjects[1].subject, "2014004_C4_02_ik");
}

TEST(PhaseFitJob, ATrialWithoutHeelStrikesIsNotedNotSilentlyDropped) {
  // the IK file alone in a folder: no C3D beside it, so no events (0 heel strikes per side); the other
  // trial trains the fit, the one without events is named in the notes for both of its sides
  test::TempDir dir;
  const std::string ik = dir.path("2014004_C4_02_ik.mot");
  std::filesystem::copy_file(test::repo_path("data/schreiber2019_subset/2014004_C4_02_ik.mot"), ik);
  eval::PhaseFitJob job;
  job.data_root = TANDEM_SOURCE_DIR;
  job.trials = {"data:schreiber2019_subset/2014001_C4_05_ik.mot", ik};
  const eval::PhaseFitJobResult r = eval::run_phase_fit_job(job);
  EXPECT_EQ(r.fit.report.strides, 2u);  // the first file's two heel strikes per side
  std::vector<std::string> mine;
  for (const std::string& n : r.notes)
    if (n.find(ik) != std::string::npos) mine.push_back(n);
  ASSERT_EQ(mine.size(), 2u);
  EXPECT_EQ(mine[0], ik + " (prosthetic L): no stride (0 heel strikes of the prosthetic side): not used");
  EXPECT_EQ(mine[1], ik + " (prosthetic R): no stride (0 heel strikes of the prosthetic side): not used");
  for (const std::string& n : r.notes) EXPECT_EQ(n.find("2014001_C4_05_ik.mot"), std::string::npos) << n;
}

}  // namespace
}  // namespace tandem
