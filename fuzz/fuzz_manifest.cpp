// Fuzz target: the trial manifest of `tandem fit clme --manifest` (io::read_trial_manifest).
#include "fuzz_common.hpp"
#include "tandem/io/manifest.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tandem;
  const std::string& path = fuzz::input_file(".json");
  fuzz::write_input(path, data, size);
  fuzz::expect_clean_or_named_error(path, [&] { (void)io::read_trial_manifest(path); });
  return 0;
}
