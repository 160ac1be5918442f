// eval::run_mlcm_fit_job (the job of `tandem fit mlcm`): the same groups, fit and cross-validation as
// the library functions called by hand on the same C3D trials and CSV, the written file as
// io::save_mlcm writes it (hip range from the option), the options the program's parser guards
// refused by the job too (io::OptionError naming the option), and an output refused before anything
// is read.
#include "tandem/eval/mlcm_job.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "io/temp_files.hpp"
#include "tandem/fit/mlcm_strides.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/markers.hpp"
#include "tandem/io/mlcm_groups.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

const char* const kFiles[] = {"2014001_C4_05.c3d", "2014004_C4_02.c3d"};
// two speeds of three subjects: every leave-one-subject-out fold keeps enough groups to fit
const char* const kCvFiles[] = {"2014001_C4_05.c3d", "2014001_C5_01.c3d", "2014004_C4_02.c3d",
                                "2014004_C5_01.c3d", "2014007_C4_04.c3d", "2014007_C5_04.c3d"};

eval::MlcmFitJob two_subjects() {
  eval::MlcmFitJob job;
  for (const char* f : kFiles) job.c3d.push_back(std::string("data:schreiber2019_subset/") + f);
  job.hip_angle_def = "thigh_inclination";
  job.data_root = TANDEM_SOURCE_DIR;
  return job;
}

const MlcmParams<double>& bundled_template() {
  static const MlcmParams<double> p = io::load_mlcm<double>(test::repo_path("params/mlcm/lv2024_subject1.json")).params;
  return p;
}

TEST(MlcmFitJob, C3dStridesFitAndCrossValidateAsTheLibraryFunctionsDo) {
  eval::MlcmFitJob job = two_subjects();
  job.c3d.clear();
  for (const char* f : kCvFiles) job.c3d.push_back(std::string("data:schreiber2019_subset/") + f);
  job.cv = true;
  job.cv_by = "subject";
  std::vector<std::string> stages;
  job.progress = [&](const std::string& stage, std::size_t done, std::size_t total) {
    if (done == total) stages.push_back(stage + " " + std::to_string(total));
  };
  const eval::MlcmFitJobResult r = eval::run_mlcm_fit_job(job);

  // by hand: one group per whole stride and side, keyed by the subject (the file name up to '_')
  std::vector<fit::MlcmGroup> groups;
  std::vector<std::string> keys;
  fit::MlcmStrideOptions so;
  so.hip = io::Joint::kThigh;
  for (const char* f : kCvFiles) {
    const fit::SagittalKinematics k =
        io::sagittal_from_markers(io::read_c3d(test::repo_path(std::string("data/schreiber2019_subset/") + f)));
    for (auto& g : fit::mlcm_groups_from_strides(k, so)) {
      groups.push_back(g);
      keys.push_back(std::string(f).substr(0, 7));
    }
  }
  eval::MlcmTrainingOptions mo;
  mo.lag_fallback_to_template = true;
  const eval::MlcmTrainingResult trained = eval::train_mlcm(groups, bundled_template(), mo);
  fit::MlcmFitOptions fo;
  fo.lag_template = bundled_template().lag;
  const fit::MlcmCvResult cv = fit::cross_validate_mlcm(groups, eval::mlcm_ranges(trained.params), fo, &keys);

  ASSERT_GT(groups.size(), 4u);
  EXPECT_EQ(r.groups, groups.size());
  EXPECT_EQ(r.input, "6 C3D file(s) (marker strides, thigh_inclination)");
  for (int i = 0; i < 6; ++i) EXPECT_EQ(r.trained.fit.phi(i), trained.fit.phi(i)) << i;
  EXPECT_EQ(r.trained.params.lag.a0, trained.params.lag.a0);
  EXPECT_EQ(r.trained.lag_from_template, trained.lag_from_template);
  EXPECT_EQ(r.trained.params.mapping.hip_min, trained.params.mapping.hip_min);
  EXPECT_EQ(r.trained.fit.rmse_deg, trained.fit.rmse_deg);
  ASSERT_TRUE(r.cross_validated);
  ASSERT_EQ(r.cross_validation.groups.size(), cv.groups.size());
  EXPECT_EQ(r.cross_validation.rmse_deg, cv.rmse_deg);
  EXPECT_EQ(r.cross_validation.rmse_deg_interior, cv.rmse_deg_interior);
  EXPECT_EQ(r.cross_validation.groups.back().rmse_deg, cv.groups.back().rmse_deg);
  // leaving a subject out is worse than fitting every group: the held-out knees are predictions
  EXPECT_GT(r.cross_validation.rmse_deg, r.trained.fit.rmse_deg);
  ASSERT_EQ(stages.size(), 2u);  // each stage finished once, in order
  EXPECT_EQ(stages[0], "lag search " + std::to_string(groups.size()));
  EXPECT_EQ(stages[1].rfind("leave-one-group-out ", 0), 0u) << stages[1];
  EXPECT_NE(r.source.find("tandem fit mlcm on 6 C3D file(s) (marker strides, thigh_inclination) (" +
                          std::to_string(groups.size()) + " groups; lag search at dt/1; Eq. 9 "),
            std::string::npos);
  EXPECT_NE(r.source.find("c3d " + test::repo_path("data/schreiber2019_subset/2014004_C4_02.c3d") + " (hash "),
            std::string::npos);

  const nlohmann::json j = r.to_json();
  EXPECT_EQ(j["c3d"], nlohmann::json(job.c3d));  // the names as given
  EXPECT_EQ(j["template"], "preset:mlcm/lv2024_subject1");
  EXPECT_TRUE(j["output"].is_null());
  EXPECT_EQ(j["groups"].size(), groups.size());
  EXPECT_EQ(j["phi_si"][3].get<double>(), trained.fit.phi(3));
  EXPECT_EQ(j["phi_kmh"][3].get<double>(), trained.fit.phi(3) / 3.6);
  EXPECT_EQ(j["cross_validation"]["rmse_deg"].get<double>(), cv.rmse_deg);
  EXPECT_EQ(j["cross_validation"]["scheme"].get<std::string>().rfind("leave-one-subject-out;", 0), 0u);
  job.cv = false;
  EXPECT_FALSE(eval::run_mlcm_fit_job(job).to_json().contains("cross_validation"));
}

TEST(MlcmFitJob, CsvGroupsAndTheWrittenFileAsTheLibraryFunctionsGiveThem) {
  test::TempDir dir;
  // five one-cycle groups at 2..6 km/h whose knee follows the hip with a growing lag
  std::string csv = "g,v_kmh,T_s,pct,hip,knee\n";
  for (int g = 0; g < 5; ++g)
    for (int i = 0; i <= 100; ++i) {
      const double p = i / 100.0, w = 2 * kPi<double>;
      char row[200];
      std::snprintf(row, sizeof row, "%d,%d,%.3f,%d,%.6f,%.6f\n", g, 2 + g, 1.4 - 0.08 * g, i,
                    25 * std::cos(w * p) + 5, 30 + 30 * std::cos(w * (p - 0.05 - 0.01 * g) + 0.3));
      csv += row;
    }
  const std::string in = dir.write("groups.csv", csv), out = dir.path("fit.json");
  eval::MlcmFitJob job;
  job.data_root = TANDEM_SOURCE_DIR;
  job.input = in;
  job.group_column = "g";
  job.speed_column = "v_kmh";
  job.speed_unit = "km/h";
  job.period_column = "T_s";
  job.phase_column = "pct";
  job.hip_column = "hip";
  job.knee_column = "knee";
  job.hip_range_deg = {-20, 35};
  job.hip_angle_def = "hip_joint";
  job.lag_subdivisions = 4;
  job.output = out;
  job.name = "csv_fit";
  const eval::MlcmFitJobResult r = eval::run_mlcm_fit_job(job);

  io::MlcmGroupColumns c;
  c.group = "g";
  c.speed = "v_kmh";
  c.speed_factor = 1 / 3.6;
  c.period = "T_s";
  c.phase = "pct";
  c.hip_deg = "hip";
  c.knee_deg = "knee";
  const std::vector<fit::MlcmGroup> groups = io::read_mlcm_groups(in, c);
  MlcmParams<double> base = bundled_template();
  base.mapping.hip_min = deg2rad(-20.0);
  base.mapping.hip_max = deg2rad(35.0);
  eval::MlcmTrainingOptions mo;
  mo.lag_subdivisions = 4;
  mo.lag_fallback_to_template = true;
  mo.hip_range_from_data = false;
  const eval::MlcmTrainingResult trained = eval::train_mlcm(groups, base, mo);

  ASSERT_EQ(r.groups, 5u);
  EXPECT_EQ(r.input, in);
  EXPECT_NEAR(r.trained.fit.groups[4].speed_ms, 6 / 3.6, 1e-12);
  for (std::size_t g = 0; g < 5; ++g) EXPECT_EQ(r.trained.fit.groups[g].search.lag_s, trained.fit.groups[g].search.lag_s);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(r.trained.fit.phi(i), trained.fit.phi(i)) << i;
  EXPECT_TRUE(r.hip_range_given);
  EXPECT_DOUBLE_EQ(rad2deg(r.trained.params.mapping.hip_min), -20.0);  // --hip-range, not the data's -20..30
  EXPECT_DOUBLE_EQ(rad2deg(r.ranges.hip_max), 35.0);
  EXPECT_FALSE(r.cross_validated);

  const io::LoadedMlcm<double> written = io::load_mlcm<double>(out);
  EXPECT_EQ(written.info.name, "csv_fit");
  EXPECT_EQ(written.info.source, r.source);
  EXPECT_EQ(r.source.rfind("tandem fit mlcm on " + in + " (5 groups; lag search at dt/4; Eq. 9 ", 0), 0u);
  // the file in the template's km/h units, read back in SI: Phi as fitted (B01, B11)
  EXPECT_NEAR(written.params.mapping.b0[1], r.trained.fit.phi(2), 1e-9);
  EXPECT_NEAR(written.params.mapping.b1[1], r.trained.fit.phi(3), 1e-9);
  EXPECT_NEAR(written.params.lag.a0, r.trained.params.lag.a0, 1e-9);
  EXPECT_EQ(r.to_json()["output"], out);
}

TEST(MlcmFitJob, RefusesTheOptionsTheProgramRefuses) {
  const auto refused = [](const eval::MlcmFitJob& job, const std::string& what) {
    try {
      (void)eval::run_mlcm_fit_job(job);
      ADD_FAILURE() << "accepted, expected: " << what;
    } catch (const io::OptionError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  refused(eval::MlcmFitJob{}, "fit mlcm: give --input (a CSV) or --c3d (trials)");
  eval::MlcmFitJob j = two_subjects();
  j.cv_by = "trial";
  refused(j, "--cv-by: expected group, file or subject, got \"trial\"");
  j = two_subjects();
  j.lag_subdivisions = 0;
  refused(j, "--lag-subdivisions: expected 1..100, got 0");
  j = two_subjects();
  j.hip_angle_def = "thigh";
  refused(j, "--hip-angle-def: expected hip_joint or thigh_inclination, got \"thigh\"");
  j = two_subjects();
  j.hip_angle_def.clear();
  refused(j, "fit mlcm: --c3d needs --hip-angle-def");
  j = two_subjects();
  j.hip_range_deg = {-20};
  refused(j, "--hip-range: expected MIN,MAX deg");
  j = two_subjects();
  j.period = 1.1;
  refused(j, "the column, period and sign options belong to --input, not --c3d");
  j = two_subjects();
  j.template_file = "preset:mlcm/none";
  refused(j, "preset:mlcm/none: no such bundled preset");
  eval::MlcmFitJob t;
  t.input = "groups.csv";
  t.cv_by = "subject";
  refused(t, "fit mlcm: --cv-by file|subject needs --c3d");
  t.cv_by = "group";
  t.leg_markers = {"A", "B", "C"};
  refused(t, "--leg-markers, --side-prefixes and --pelvis-markers belong to --c3d");
  t.leg_markers.clear();
  refused(t, "--input needs --group-column, --phase-column, --hip-column and --knee-column");
  t.group_column = t.phase_column = t.hip_column = t.knee_column = "x";
  refused(t, "give --speed-column or --froude-column");
  t.froude_column = "fr";
  refused(t, "--froude-column needs --leg-length");
  t.leg_length = 0.9;
  refused(t, "give --period-column, --period-table or --period");
  t.period = 1.0;
  t.output = "out.json";
  refused(t, "--output needs --hip-angle-def");
  t.speed_unit = "mph";
  refused(t, "--speed-unit: expected m/s or km/h, got mph");
}

TEST(MlcmFitJob, RefusesAnExistingOutputBeforeReadingAnything) {
  test::TempDir dir;
  const std::string out = dir.write("keep.json", "old");
  eval::MlcmFitJob job = two_subjects();
  job.c3d = {dir.path("missing.c3d")};  // would fail as "cannot open" if it were read
  job.output = out;
  try {
    (void)eval::run_mlcm_fit_job(job);
    ADD_FAILURE() << "accepted an existing output";
  } catch (const io::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("exists (give --force"), std::string::npos) << e.what();
  }
  EXPECT_EQ(test::slurp(out), "old");
  job = two_subjects();
  job.output = test::repo_path("data/schreiber2019_subset/2014001_C4_05.c3d");  // an input
  job.force = true;
  EXPECT_THROW((void)eval::run_mlcm_fit_job(job), io::OptionError);
}

}  // namespace
}  // namespace tandem
