// Writes the generated part of the fuzz seed corpus (the bundled files are the rest, see
// CMakeLists.txt): small synthetic C3D files in every processor format and storage (the writer of
// the reader's own tests), run logs (a closed one, an unclosed one), and a run.json.
//   tandem_fuzz_make_seeds <seed folder>   (creates <folder>/c3d, run_log, run_record)
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "../tests/io/c3d_writer.hpp"
#include "tandem/io/run_record.hpp"
#include "tandem/runtime/log.hpp"

namespace fs = std::filesystem;

static void put(const fs::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << bytes;
}

int main(int argc, char** argv) {
  using namespace tandem;
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s SEED_DIR\n", argv[0]);
    return 2;
  }
  const fs::path root(argv[1]);
  for (const char* d : {"c3d", "run_log", "run_record"}) fs::create_directories(root / d);

  int n = 0;
  for (auto proc : {io::C3dProcessor::kIntel, io::C3dProcessor::kDec, io::C3dProcessor::kMips})
    for (bool floats : {false, true}) put(root / "c3d" / ("synth_" + std::to_string(n++) + ".c3d"), test::write_c3d(test::synth(proc, floats)));

  runtime::LogHeader h = runtime::make_header(100, true, "mlcm", "sim", "0123456789abcdef", "params/mlcm/x.json");
  std::vector<runtime::LogRecord> recs(3);
  for (std::size_t i = 0; i < recs.size(); ++i) {
    recs[i].tick = i;
    recs[i].seq = static_cast<std::uint32_t>(i);
    recs[i].t = 0.01 * static_cast<double>(i);
    recs[i].torque = 1.5 * static_cast<double>(i);
  }
  recs[2].kind = static_cast<std::uint32_t>(runtime::RecordKind::kFault);
  runtime::write_log((root / "run_log" / "closed.tlog").string(), h, recs);
  {
    std::string b;
    std::ifstream f(root / "run_log" / "closed.tlog", std::ios::binary);
    b.assign(std::istreambuf_iterator<char>(f), {});
    put(root / "run_log" / "cut.tlog", b.substr(0, b.size() - 100));
  }

  io::RunRecord r;
  r.kind = "replay";
  r.controller = "mlcm";
  r.params_path = "/x/params.json";
  r.params_name = "x";
  r.params_hash = "0123456789abcdef";
  r.input = "trial.csv";
  r.files = {{"params", "/x/params.json", "0123456789abcdef"}};
  r.command = "tandem replay";
  r.notes = {"a note"};
  r.metrics = {{"knee_rmse_deg", 3.5}, {"nan_metric", std::nan("")}};
  r.events = {{0.01, 'R', "heel_strike"}, {0.02, 'L', "toe_off"}};
  r.columns = {"t_s", "knee_measured_deg", "torque_nm"};
  r.series.resize(3, 3);
  r.series << 0, 1, 2, 0.01, 1.5, 2.5, 0.02, 2, 3;
  const fs::path tmp = root / "run_record" / "tmp_run";
  fs::remove_all(tmp);
  io::write_run(tmp.string(), r);
  fs::copy_file(tmp / "run.json", root / "run_record" / "run.json", fs::copy_options::overwrite_existing);
  fs::remove_all(tmp);
  return 0;
}
