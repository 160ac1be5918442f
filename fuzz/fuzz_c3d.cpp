// Fuzz target: the C3D reader (io::read_c3d) and the trial of its Plug-in-Gait angle points
// (io::c3d_to_trial with the built-in map), as `--trial x.c3d` reads it.
#include "fuzz_common.hpp"
#include "tandem/io/c3d.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tandem;
  const std::string& path = fuzz::input_file(".c3d");
  fuzz::write_input(path, data, size);
  fuzz::expect_clean_or_named_error(path, [&] {
    const io::C3dFile f = io::read_c3d(path);
    try {
      (void)io::c3d_to_trial(f, io::plugin_gait_map(io::plugin_gait_suffix(f)));
    } catch (const io::DataError& e) {
      // most inputs lack the angle points: fine, as long as the message names the file
      if (std::string(e.what()).find(path) == std::string::npos) fuzz::finding("DataError without the file name", e.what());
    }
  });
  return 0;
}
