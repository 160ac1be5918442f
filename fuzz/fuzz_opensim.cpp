// Fuzz target: the OpenSim .mot/.sto reader (io::read_storage) and its trial with the built-in IK
// map (io::storage_to_trial), as `--trial x_ik.mot` reads it.
#include "fuzz_common.hpp"
#include "tandem/io/opensim.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tandem;
  const std::string& path = fuzz::input_file(".mot");
  fuzz::write_input(path, data, size);
  static const io::ColumnMap map = io::opensim_ik_map(+1);
  fuzz::expect_clean_or_named_error(path, [&] {
    const io::StorageFile f = io::read_storage(path);
    (void)io::storage_to_trial(f, map);
  });
  return 0;
}
