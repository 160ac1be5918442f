// Fuzz target: the JSON column map (io::parse_column_map from text, io::load_column_map from a file).
#include "fuzz_common.hpp"
#include "tandem/io/csv_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tandem;
  const std::string& path = fuzz::input_file(".json");
  fuzz::write_input(path, data, size);
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expect_clean_or_named_error("fuzz_map_text", [&] { (void)io::parse_column_map(text, "fuzz_map_text"); });
  fuzz::expect_clean_or_named_error(path, [&] { (void)io::load_column_map(path); });
  return 0;
}
