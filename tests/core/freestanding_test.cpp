// The real-time core must compile freestanding: no exceptions, no RTTI, no iostream, no clock reads,
// no heap in the loop. The compile flags enforce the first two; this test inspects the built core
// library's undefined symbols for the rest (and for anything that would throw).
#include <cstdio>
#include <string>
#include <vector>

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

// The undefined symbol names of the library, one per entry ("U name" lines of nm -C).
std::vector<std::string> names_of(const std::string& nm_output) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while (pos < nm_output.size()) {
    std::size_t end = nm_output.find('\n', pos);
    if (end == std::string::npos) end = nm_output.size();
    const std::string line = nm_output.substr(pos, end - pos);
    const std::size_t u = line.find("U ");
    if (u != std::string::npos) out.push_back(line.substr(u + 2));
    pos = end + 1;
  }
  return out;
}

TEST(Freestanding, CoreLibraryUsesNoExceptionsIostreamClockOrStdAllocation) {
  const std::string lib = std::string(TANDEM_BINARY_DIR) + "/libtandem_core.a";
  const std::vector<std::string> syms = names_of(undefined_symbols(lib));
  ASSERT_FALSE(syms.empty()) << "nm produced no output for " << lib;
  // exact C names (sanitizer builds add __asan_stack_malloc_* etc., which are not allocations)
  for (const char* bad : {"malloc", "calloc", "realloc", "free", "aligned_alloc", "posix_memalign", "printf", "puts",
                          "clock_gettime", "gettimeofday", "time", "__cxa_throw", "__cxa_allocate_exception"}) {
    for (const std::string& s : syms) EXPECT_NE(s, bad) << "core references " << bad;
  }
  // C++ names by prefix
  for (const char* bad : {"operator new", "std::ios_base", "std::basic_ostream", "std::cout", "std::chrono",
                          "typeinfo for", "std::__throw"}) {
    for (const std::string& s : syms) EXPECT_NE(s.rfind(bad, 0), 0u) << "core references " << s;
  }
}

}  // namespace
