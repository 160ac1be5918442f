// The real-time core must compile freestanding: no exceptions, no RTTI, no iostream, no clock reads,
// no heap in the loop. The compile flags enforce the first two; this test inspects the built core
// library's undefined symbols for the rest (and for anything that would throw).
#include <cstdio>
#include <string>

#include "test_util.hpp"

namespace {

std::string undefined_symbols(const std::string& lib) {
  const std::string cmd = "nm -C --undefined-only " + lib + " 2>/dev/null";
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  pclose(p);
  return out;
}

TEST(Freestanding, CoreLibraryUsesNoExceptionsIostreamClockOrStdAllocation) {
  const std::string lib = std::string(TANDEM_BINARY_DIR) + "/libtandem_core.a";
  const std::string syms = undefined_symbols(lib);
  ASSERT_NE(syms.find("U "), std::string::npos) << "nm produced no output for " << lib;
  for (const char* bad : {"__cxa_throw", "__cxa_allocate_exception", "std::ios_base", "std::cout", "printf",
                          "clock_gettime", "gettimeofday", "std::chrono", "typeinfo for", "operator new",
                          "malloc", "std::__throw"}) {
    EXPECT_EQ(syms.find(bad), std::string::npos) << "core references " << bad;
  }
}

}  // namespace
