// Shared helpers of the tandem test suite.
#pragma once

#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <cstddef>
#include <filesystem>
#include <mutex>
#include <set>
#include <string>

namespace tandem::test {

/// The scalar types every core test runs in.
using Scalars = ::testing::Types<float, double>;

/// Tolerance that follows the precision: `dbl` for double, `flt` for float.
template <typename S>
constexpr double tol(double dbl, double flt) {
  return sizeof(S) == sizeof(double) ? dbl : flt;
}

/// Vendored data of the repository (data/...).
inline std::string repo_path(const std::string& rel) { return std::string(TANDEM_SOURCE_DIR) + "/" + rel; }

/// The team's shared data folder (../shared/data), or "" when absent (optional tests skip).
inline std::string shared_data(const std::string& rel) {
  const std::string p = std::string(TANDEM_SHARED_DATA_DIR) + "/" + rel;
  return std::filesystem::exists(p) ? p : std::string();
}

#define TANDEM_REQUIRE_SHARED(var, rel)                                             \
  const std::string var = ::tandem::test::shared_data(rel);                        \
  if (var.empty()) GTEST_SKIP() << "../shared/data/" << (rel) << " not present"

/// A folder of temporary files private to the running test *and* process: ctest runs every test
/// in its own process, in parallel, so fixed names in the temp or build folder race between tests.
/// Created on first use; every such folder is removed when the test process exits.
inline std::filesystem::path test_temp_dir() {
  struct Registry {
    std::mutex m;
    std::set<std::filesystem::path> dirs;
    ~Registry() {
      std::error_code ec;
      for (const auto& d : dirs) std::filesystem::remove_all(d, ec);
    }
  };
  static Registry reg;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string("tandem_") + (info ? info->test_suite_name() : "global") + "." +
                     (info ? info->name() : "none") + "." + std::to_string(::getpid());
  for (char& c : name)
    if (c == '/') c = '_';
  const auto dir = std::filesystem::temp_directory_path() / name;
  std::lock_guard<std::mutex> lock(reg.m);
  if (reg.dirs.insert(dir).second) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
  }
  return dir;
}

/// The path of `file` inside test_temp_dir() (the file itself is not created).
inline std::string temp_path(const std::string& file) { return (test_temp_dir() / file).string(); }

/// Counts heap allocations made by this thread while a guard is alive (global operator new hook).
class AllocationCounter {
 public:
  AllocationCounter();
  ~AllocationCounter();
  std::size_t count() const;
};

}  // namespace tandem::test
