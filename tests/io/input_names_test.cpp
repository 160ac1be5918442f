// The naming rule of file arguments (tandem/io/input_names.hpp, docs/parameter_files.md "Naming
// files"), shared by the command line and the Python module: preset:/data: names under a bundled
// folder, every other path exactly as given.
#include "tandem/io/input_names.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "io/temp_files.hpp"

namespace tandem::io {
namespace {

namespace fs = std::filesystem;

/// A bundled folder of our own: two presets and one data file, and a file beside params/ that a
/// ".." name would reach.
struct Bundle {
  test::TempDir dir;
  std::string root;
  Bundle() {
    root = dir.path("share");
    fs::create_directories(root + "/params/clme");
    fs::create_directories(root + "/params/supervisor");
    fs::create_directories(root + "/data/lab");
    fs::create_directories(dir.path("cwd/params/clme"));
    write(root + "/params/clme/level.json", "{}");
    write(root + "/params/supervisor/knee.json", "{}");
    write(root + "/params/notes.txt", "not a preset");
    write(root + "/data/lab/walk.csv", "t\n0\n");
    write(root + "/secret.json", "{}");
  }
  static void write(const std::string& p, const std::string& text) {
    std::ofstream f(p, std::ios::binary);
    f << text;
  }
};

/// Runs the test body in another current directory and comes back.
class InDirectory {
 public:
  explicit InDirectory(const std::string& d) : old_(fs::current_path()) { fs::current_path(d); }
  ~InDirectory() { fs::current_path(old_); }

 private:
  fs::path old_;
};

std::string message_of(const std::string& name, const std::string& root) {
  try {
    resolve_input(name, root);
  } catch (const InputNameError& e) {
    return e.what();
  }
  ADD_FAILURE() << name << ": no InputNameError";
  return "";
}

TEST(InputNames, APresetIsTheBundledParameterFile) {
  const Bundle b;
  EXPECT_EQ(resolve_input("preset:clme/level", b.root), b.root + "/params/clme/level.json");
  EXPECT_EQ(resolve_input("preset:supervisor/knee", b.root), b.root + "/params/supervisor/knee.json");
  // the file name with its extension names the same preset
  EXPECT_EQ(resolve_input("preset:clme/level.json", b.root), b.root + "/params/clme/level.json");
  // whatever the current directory holds
  const InDirectory cwd(b.dir.path("cwd"));
  Bundle::write("params/clme/level.json", "{\"local\": 1}");
  EXPECT_EQ(resolve_input("preset:clme/level", b.root), b.root + "/params/clme/level.json");
}

TEST(InputNames, ADataNameIsTheBundledDataFileUnchecked) {
  const Bundle b;
  EXPECT_EQ(resolve_input("data:lab/walk.csv", b.root), b.root + "/data/lab/walk.csv");
  // not checked here: the reader that opens it names the missing file
  EXPECT_EQ(resolve_input("data:lab/missing.csv", b.root), b.root + "/data/lab/missing.csv");
}

TEST(InputNames, APlainRelativePathIsNeverLookedUpElsewhere) {
  const Bundle b;
  const InDirectory cwd(b.dir.path("cwd"));
  // exists only in the bundled folder: still the current directory's (missing) file
  EXPECT_EQ(resolve_input("params/supervisor/knee.json", b.root), "params/supervisor/knee.json");
  EXPECT_EQ(resolve_input("./params/clme/level.json", b.root), "./params/clme/level.json");
  EXPECT_EQ(resolve_input("/abs/x.c3d", b.root), "/abs/x.c3d");
  EXPECT_EQ(resolve_input("", b.root), "");
  // a name that only looks like one: no prefix at the start
  EXPECT_EQ(resolve_input("x/preset:clme/level", b.root), "x/preset:clme/level");
  EXPECT_FALSE(is_bundled_name("x/preset:clme/level"));
  EXPECT_TRUE(is_bundled_name("preset:clme/level"));
  EXPECT_TRUE(is_bundled_name("data:lab/walk.csv"));
}

TEST(InputNames, ThePythonFallbackTriesTheBundledFolderOnlyForAMissingRelativePath) {
  const Bundle b;
  const InDirectory cwd(b.dir.path("cwd"));
  constexpr PlainPath kOr = PlainPath::kOrBundled;
  // missing here, present there
  EXPECT_EQ(resolve_input("params/supervisor/knee.json", b.root, kOr), b.root + "/params/supervisor/knee.json");
  EXPECT_EQ(resolve_input("./params/supervisor/../supervisor/knee.json", b.root, kOr),
            b.root + "/params/supervisor/knee.json");
  // present here: the local file
  Bundle::write("params/clme/level.json", "{}");
  EXPECT_EQ(resolve_input("params/clme/level.json", b.root, kOr), "params/clme/level.json");
  // missing in both: unchanged, for the reader's error
  EXPECT_EQ(resolve_input("params/clme/none.json", b.root, kOr), "params/clme/none.json");
  EXPECT_EQ(resolve_input("/abs/x.c3d", b.root, kOr), "/abs/x.c3d");
  // preset: and data: names are the same as for the command line
  EXPECT_EQ(resolve_input("preset:clme/level", b.root, kOr), b.root + "/params/clme/level.json");
  EXPECT_THROW(resolve_input("preset:clme/none", b.root, kOr), InputNameError);
}

TEST(InputNames, AMissingPresetNamesWhatWasAskedWhereItLookedAndWhatThereIs) {
  const Bundle b;
  const std::string m = message_of("preset:clme/none", b.root);
  EXPECT_EQ(m.rfind("preset:clme/none: no such bundled preset", 0), 0u) << m;
  EXPECT_NE(m.find("looked for " + b.root + "/params/clme/none.json"), std::string::npos) << m;
  // the list holds the .json files only, sorted, without extension
  EXPECT_NE(m.find("bundled presets: clme/level, supervisor/knee)"), std::string::npos) << m;
  EXPECT_NE(message_of("preset:", b.root).find("no such bundled preset"), std::string::npos);
  // a folder of presets is not a preset
  EXPECT_NE(message_of("preset:clme", b.root).find("no such bundled preset"), std::string::npos);
  // an empty bundled folder says so
  const std::string e = message_of("preset:clme/level", b.dir.path("nowhere"));
  EXPECT_NE(e.find("bundled presets: none found"), std::string::npos) << e;
  static_assert(std::is_base_of_v<std::invalid_argument, InputNameError>, "a usage error, ValueError in Python");
}

TEST(InputNames, NamesThatClimbOutOfTheBundledFolderAreRefused) {
  const Bundle b;
  // <root>/params/../secret.json exists, and is still not a preset
  EXPECT_NE(message_of("preset:../secret", b.root).find("no such bundled preset"), std::string::npos);
  EXPECT_NE(message_of("preset:clme/../../secret.json", b.root).find("no such bundled preset"), std::string::npos);
  const std::string d = message_of("data:../params/clme/level.json", b.root);
  EXPECT_EQ(d.rfind("data:../params/clme/level.json: expected data:<folder>/<file>", 0), 0u) << d;
  EXPECT_NE(d.find("under " + b.root + "/data"), std::string::npos) << d;
  EXPECT_NE(message_of("data:", b.root).find("expected data:<folder>/<file>"), std::string::npos);
  // the same under the Python fallback
  EXPECT_THROW(resolve_input("data:lab/../../secret.json", b.root, PlainPath::kOrBundled), InputNameError);
}

TEST(InputNames, TheSourceTreeBundlesThePublishedPresets) {
  const std::vector<std::string> p = bundled_presets(TANDEM_SOURCE_DIR);
  for (const char* want : {"clme/vallery2009_level", "mlcm/lv2024_subject1", "fsm/default_knee", "supervisor/lv2024_knee"})
    EXPECT_NE(std::find(p.begin(), p.end(), want), p.end()) << want;
  EXPECT_TRUE(std::is_sorted(p.begin(), p.end()));
  EXPECT_TRUE(fs::is_regular_file(resolve_input("preset:fsm/default_knee", TANDEM_SOURCE_DIR)));
  EXPECT_TRUE(fs::is_regular_file(resolve_input("data:btk_plugingait/PiG_Motion3_FF.c3d", TANDEM_SOURCE_DIR)));
}

}  // namespace
}  // namespace tandem::io
