// Table reading throughput (MB/s of text): io::parse_table on a comma-separated table in memory, and
// io::read_csv (file read, parse, column map, trial checks) on the same text as a file. The text is the
// bundled Plug-in-Gait angle export (data/btk_plugingait/PiG_Motion3_FF_angles.csv: time and four
// angles, 4 decimals) repeated to about 8 MB, the time column continued so that it keeps increasing.
// Run: ./build/bench/tandem_bench --benchmark_filter=Table
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tandem/io/csv_reader.hpp"

namespace {

const std::string& big_csv() {
  static const std::string text = [] {
    std::ifstream f(std::string(TANDEM_SOURCE_DIR) + "/data/btk_plugingait/PiG_Motion3_FF_angles.csv");
    std::string header, line;
    std::getline(f, header);
    std::vector<std::string> rows;  // the cells after the time column
    while (std::getline(f, line))
      if (!line.empty()) rows.push_back(line.substr(line.find(',')));
    std::string out = header + "\n";
    char buf[32];
    for (std::size_t i = 0; out.size() < 8'000'000; ++i) {
      std::snprintf(buf, sizeof buf, "%.4f", 0.01 * static_cast<double>(i));
      out += buf;
      out += rows[i % rows.size()];
      out += '\n';
    }
    return out;
  }();
  return text;
}

void BM_TableParseCsv(benchmark::State& state) {
  const std::string& text = big_csv();
  for (auto _ : state) {
    auto t = tandem::io::parse_table(text, "bench.csv");
    benchmark::DoNotOptimize(t.data.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(text.size()));
  state.SetLabel(std::to_string(text.size() / 1000) + " kB, 5 columns");
}
BENCHMARK(BM_TableParseCsv)->Unit(benchmark::kMillisecond);

void BM_TableReadCsvTrial(benchmark::State& state) {
  const std::string& text = big_csv();
  const auto path = std::filesystem::temp_directory_path() / ("tandem_bench_table." + std::to_string(::getpid()) + ".csv");
  std::ofstream(path, std::ios::binary) << text;
  using namespace tandem::io;
  ColumnMap map;
  map.time_column = "time_s";
  map.add("hip_flexion_l_deg", Joint::kHip, Side::kLeft, Quantity::kAngle, Unit::kDeg, 1)
      .add("knee_flexion_l_deg", Joint::kKnee, Side::kLeft, Quantity::kAngle, Unit::kDeg, 1)
      .add("hip_flexion_r_deg", Joint::kHip, Side::kRight, Quantity::kAngle, Unit::kDeg, 1)
      .add("knee_flexion_r_deg", Joint::kKnee, Side::kRight, Quantity::kAngle, Unit::kDeg, 1);
  for (auto _ : state) {
    auto tr = read_csv(path.string(), map);
    benchmark::DoNotOptimize(tr.time.data());
  }
  std::filesystem::remove(path);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(text.size()));
  state.SetLabel(std::to_string(text.size() / 1000) + " kB, 5 columns, through the column map");
}
BENCHMARK(BM_TableReadCsvTrial)->Unit(benchmark::kMillisecond);

}  // namespace
