// Fuzz target: the controller parameter files (io::load_controller, which dispatches on "method" to
// load_clme / load_mlcm / load_fsm), in double and float as the program and the firmware host use them.
#include "fuzz_common.hpp"
#include "tandem/io/params.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tandem;
  const std::string& path = fuzz::input_file(".json");
  fuzz::write_input(path, data, size);
  fuzz::expect_clean_or_named_error(path, [&] { (void)io::load_controller<double>(path); });
  fuzz::expect_clean_or_named_error(path, [&] { (void)io::load_controller<float>(path); });
  return 0;
}
