// Fuzz target: the run directory `tandem report` reads (io::read_run): the input is its run.json,
// beside a fixed valid timeseries.csv of 3 rows.
#include <filesystem>

#include "fuzz_common.hpp"
#include "tandem/io/run_record.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tandem;
  static const std::string dir = [] {
    const std::string d = fuzz::input_file("_run");
    std::filesystem::create_directories(d);
    const std::string csv = "t_s,knee_measured_deg,torque_nm\n0,1,2\n0.01,1.5,2.5\n0.02,2,3\n";
    fuzz::write_input(d + "/timeseries.csv", reinterpret_cast<const std::uint8_t*>(csv.data()), csv.size());
    return d;
  }();
  fuzz::write_input(dir + "/run.json", data, size);
  fuzz::expect_clean_or_named_error(dir, [&] { (void)io::read_run(dir); });
  return 0;
}
