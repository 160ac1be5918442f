// Fuzz target: the binary run log of `tandem run --log` / `--backend replay --input`
// (runtime::read_log).
#include "fuzz_common.hpp"
#include "tandem/runtime/log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tandem;
  const std::string& path = fuzz::input_file(".tlog");
  fuzz::write_input(path, data, size);
  fuzz::expect_clean_or_named_error(path, [&] { (void)runtime::read_log(path); });
  return 0;
}
