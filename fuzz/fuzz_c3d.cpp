// Fuzz target: the C3D reader (io::read_c3d), the trial of its Plug-in-Gait angle points
// (io::c3d_to_trial with the built-in map), as `--trial x.c3d` reads it, and the sagittal angles of
// its markers (io::sagittal_from_markers: labels, gaps trimmed, filled or refused), as `--c3d` reads it.
#include "fuzz_common.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/markers.hpp"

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
    try {
      const fit::SagittalKinematics k = io::sagittal_from_markers(f);
      for (const io::Channel& c : k.trial.channels)
        if (!c.values.allFinite()) fuzz::finding("non-finite marker angle", c.source);
    } catch (const io::DataError& e) {
      // most inputs lack the marker set or have gaps: fine, as long as the message names the file
      if (std::string(e.what()).find(path) == std::string::npos) fuzz::finding("DataError without the file name", e.what());
    }
  });
  return 0;
}
