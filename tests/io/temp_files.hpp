// Corrupted copies of vendored files, made at run time in a per-test temporary folder.
#pragma once

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace tandem::test {

inline std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  EXPECT_TRUE(f.good()) << "cannot open " << path;
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// A folder under the system temp dir, private to the test and process, removed when the test ends.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string("tandem_") + (info ? info->test_suite_name() : "x") + "_" + (info ? info->name() : "y") +
                       "_" + std::to_string(::getpid());
    for (char& c : name)
      if (c == '/') c = '_';
    dir_ = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  /// The path of `name` inside the folder (nothing is created).
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  /// Writes `bytes` to a file in the folder and returns its path.
  std::string write(const std::string& name, const std::string& bytes) const {
    const std::string p = (dir_ / name).string();
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f << bytes;
    return p;
  }

 private:
  std::filesystem::path dir_;
};

/// Runs `fn`, expects an exception of type E whose message contains every fragment.
template <typename E, typename Fn>
void expect_error(Fn&& fn, std::initializer_list<std::string> fragments) {
  try {
    fn();
    ADD_FAILURE() << "no exception thrown (expected one with \"" << *fragments.begin() << "\")";
  } catch (const E& e) {
    const std::string m = e.what();
    for (const auto& f : fragments) EXPECT_NE(m.find(f), std::string::npos) << "message \"" << m << "\" lacks \"" << f << "\"";
  }
}

}  // namespace tandem::test
