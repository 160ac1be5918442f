// Fuzz target: the supervisor file (io::load_supervisor; io::parse_supervisor reads the "supervisor"
// block of a controller parameter file from its text).
#include "fuzz_common.hpp"
#include "tandem/io/params_supervisor.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tandem;
  const std::string& path = fuzz::input_file(".json");
  fuzz::write_input(path, data, size);
  fuzz::expect_clean_or_named_error(path, [&] { (void)io::load_supervisor<double>(path); });
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expect_clean_or_named_error("fuzz_supervisor_text",
                                    [&] { (void)io::parse_supervisor<float>(text, "fuzz_supervisor_text"); });
  return 0;
}
