// Shared helpers of the tandem test suite.
#pragma once

#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <filesystem>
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

/// Counts heap allocations made by this thread while a guard is alive (global operator new hook).
class AllocationCounter {
 public:
  AllocationCounter();
  ~AllocationCounter();
  std::size_t count() const;
};

}  // namespace tandem::test
