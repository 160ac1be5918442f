// Fuzz target: the CSV reader with a column map (io::read_csv, the reader of `--trial x.csv`) and
// the events CSV reader (io::read_events_csv), on the same bytes.
#include "fuzz_common.hpp"
#include "tandem/io/csv_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tandem;
  const std::string& path = fuzz::input_file(".csv");
  fuzz::write_input(path, data, size);
  static const io::ColumnMap map = [] {
    io::ColumnMap m;  // the bundled BTK angle CSVs' map (data/btk_plugingait/angles_map.json)
    m.origin = "fuzz map";
    m.time_column = "time_s";
    m.add("hip_flexion_l_deg", io::Joint::kHip, io::Side::kLeft, io::Quantity::kAngle, io::Unit::kDeg, 1)
        .add("knee_flexion_l_deg", io::Joint::kKnee, io::Side::kLeft, io::Quantity::kAngle, io::Unit::kDeg, 1)
        .add("hip_flexion_r_deg", io::Joint::kHip, io::Side::kRight, io::Quantity::kAngle, io::Unit::kDeg, 1)
        .add("knee_flexion_r_deg", io::Joint::kKnee, io::Side::kRight, io::Quantity::kAngle, io::Unit::kDeg, 1);
    return m;
  }();
  fuzz::expect_clean_or_named_error(path, [&] { (void)io::read_csv(path, map); });
  fuzz::expect_clean_or_named_error(path, [&] { (void)io::read_events_csv(path); });
  return 0;
}
