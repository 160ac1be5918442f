// tandem_create_for_side (C ABI version 3): a parameter file that records the other prosthetic side
// is refused with a message naming the file and both sides; a file without the field (the paper
// presets) or with "any" works for both legs; the older create calls do not look at the side; the
// controller made for a side steps exactly as the one of tandem_create_with_supervisor.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "io/temp_files.hpp"
#include "tandem/capi/tandem.h"
#include "test_util.hpp"

namespace tandem {
namespace {

std::string clme_for(const test::TempDir& d, const std::string& side) {
  nlohmann::json j = nlohmann::json::parse(test::slurp(test::repo_path("params/clme/vallery2009_level.json")));
  j["prosthetic_side"] = side;
  return d.write("clme_" + side + ".json", j.dump(2));
}

TEST(CApiSide, ABadSideOrAFileForTheOtherLegIsRefused) {
  EXPECT_EQ(tandem_abi_version(), 3);
  EXPECT_EQ(TANDEM_PROSTHETIC_LEFT, 1);
  EXPECT_EQ(TANDEM_PROSTHETIC_RIGHT, 2);
  test::TempDir d;
  const std::string left = clme_for(d, "left");
  EXPECT_EQ(tandem_create_for_side(left.c_str(), nullptr, 1000, TANDEM_PROSTHETIC_RIGHT), nullptr);
  const std::string e = tandem_last_error();
  EXPECT_NE(e.find("tandem_create_for_side: " + left +
                   ": field prosthetic_side: the file is for the left prosthetic side, not the right one"),
            std::string::npos)
      << e;
  for (int bad : {0, 3, -1, int{'L'}}) {
    EXPECT_EQ(tandem_create_for_side(left.c_str(), nullptr, 1000, bad), nullptr) << bad;
    EXPECT_NE(std::string(tandem_last_error()).find("prosthetic_side: expected TANDEM_PROSTHETIC_LEFT (1) or "
                                                    "TANDEM_PROSTHETIC_RIGHT (2)"),
              std::string::npos)
        << tandem_last_error();
  }
  EXPECT_EQ(tandem_create_for_side(nullptr, nullptr, 1000, TANDEM_PROSTHETIC_LEFT), nullptr);
  EXPECT_NE(std::string(tandem_last_error()).find("param_path is NULL"), std::string::npos);
  // the rate is still checked
  EXPECT_EQ(tandem_create_for_side(left.c_str(), nullptr, -1, TANDEM_PROSTHETIC_LEFT), nullptr);
  EXPECT_NE(std::string(tandem_last_error()).find("rate"), std::string::npos) << tandem_last_error();
}

TEST(CApiSide, TheOwnLegAndFilesWithoutASideWork) {
  test::TempDir d;
  const std::string left = clme_for(d, "left"), any = clme_for(d, "any");
  const std::string preset = test::repo_path("params/clme/vallery2009_level.json");
  struct Case {
    std::string path;
    int side;
  };
  for (const Case& c : {Case{left, TANDEM_PROSTHETIC_LEFT}, Case{any, TANDEM_PROSTHETIC_LEFT},
                        Case{any, TANDEM_PROSTHETIC_RIGHT}, Case{preset, TANDEM_PROSTHETIC_LEFT},
                        Case{preset, TANDEM_PROSTHETIC_RIGHT}}) {
    tandem_controller* a = tandem_create_for_side(c.path.c_str(), nullptr, 1000, c.side);
    ASSERT_NE(a, nullptr) << c.path << " " << c.side << ": " << tandem_last_error();
    EXPECT_STREQ(tandem_last_error(), "");
    // the same stack as tandem_create_with_supervisor: identical commands
    tandem_controller* b = tandem_create_with_supervisor(c.path.c_str(), nullptr, 1000);
    ASSERT_NE(b, nullptr) << tandem_last_error();
    tandem_enable(a);
    tandem_enable(b);
    for (unsigned k = 0; k < 300; ++k) {
      tandem_sample s{};
      s.t = 0.001 * k;
      s.seq = k;
      s.human_angle[0] = 0.3 * std::sin(6.0 * s.t);
      s.human_angle[1] = 0.5 + 0.4 * std::sin(6.0 * s.t - 1.0);
      s.human_velocity[0] = 1.8 * std::cos(6.0 * s.t);
      s.human_velocity[1] = 2.4 * std::cos(6.0 * s.t - 1.0);
      s.motor_angle = 91.0 * 0.4;
      tandem_command x, y;
      ASSERT_EQ(tandem_step(a, &s, &x), 0);
      ASSERT_EQ(tandem_step(b, &s, &y), 0);
      ASSERT_EQ(x.torque, y.torque) << k;
      ASSERT_EQ(x.faults, y.faults) << k;
    }
    tandem_destroy(a);
    tandem_destroy(b);
  }
  // the older calls do not check the side (their behaviour is unchanged)
  tandem_controller* c = tandem_create(left.c_str(), 1000);
  EXPECT_NE(c, nullptr) << tandem_last_error();
  tandem_destroy(c);
}

}  // namespace
}  // namespace tandem
