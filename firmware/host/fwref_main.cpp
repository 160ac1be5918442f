// tandem_fwref: the PC side of the firmware check (docs/firmware.md).
//
//   tandem_fwref                      prints the run-loop protocol of the host float build (the same
//                                     run.cpp and generated table as the firmware image)
//   tandem_fwref --compare FW.txt [--root DIR] [--tol X] [--icount-shift K] [--cpu-hz F] [--rate-hz R]
//     1. runs the table on the host in float (the generated parameters, as on the target);
//     2. checks that the generated parameters are the parameter files: the same stream through
//        tandem::io::load_controller<float>(file) (supervised entries: + load_supervisor<float>)
//        must give bit-identical outputs;
//     3. the same in double for scale: float vs double differences (information);
//     4. compares the firmware's output FW.txt with step 1 sample by sample: equal sample sets and
//        fault bits, each value within tol * max(1, max |value| of its channel over the run);
//     5. with --icount-shift: instructions per step from the firmware's SysTick ticks.
//   Exit status 0 when everything matched.
#include <algorithm>
#include <array>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <stdexcept>
#include <sstream>
#include <string>
#include <vector>

#include "fw_table.hpp"
#include "run.hpp"
#include "tandem/core/supervised_controller.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/params_supervisor.hpp"

namespace {

using tandem::fw::kControllerCount;
using tandem::fw::kControllers;
using tandem::fw::kInputCount;
using tandem::fw::kInputs;

constexpr int kChannels = 5;
const char* const kChannelNames[kChannels] = {"torque [N m]", "ref_angle [rad]", "ref_velocity [rad/s]",
                                              "raw_angle [rad]", "raw_velocity [rad/s]"};

struct Row {
  unsigned ctrl = 0;
  std::uint32_t seq = 0;
  std::uint32_t faults = 0;
  float v[kChannels] = {};
};

float from_bits(std::uint32_t b) {
  float f;
  std::memcpy(&f, &b, sizeof f);
  return f;
}

std::vector<std::string> g_lines;
void capture(const char* line) { g_lines.emplace_back(line); }
std::uint64_t no_timer() { return 0; }
void no_paint() {}
std::uint32_t no_peak() { return 0; }
std::uint32_t no_allocs() { return 0; }

bool parse_row(const std::string& line, Row& r) {
  if (line.rfind("S ", 0) != 0) return false;
  unsigned c, seq;
  unsigned f[1 + kChannels];
  if (std::sscanf(line.c_str(), "S %u %u %x %x %x %x %x %x", &c, &seq, &f[0], &f[1], &f[2], &f[3], &f[4], &f[5]) != 8)
    return false;
  r.ctrl = c;
  r.seq = seq;
  r.faults = f[0];
  for (int k = 0; k < kChannels; ++k) r.v[k] = from_bits(f[1 + k]);
  return true;
}

/// A table entry loaded from its parameter file(s) on the host: "ctrl.json" through
/// load_controller<S>(), "ctrl.json+supervisor.json" as that controller behind a SupervisedController
/// configured from load_supervisor<S>() (enabled after every reset, as the firmware's start()).
template <typename S>
struct HostEntry {
  std::unique_ptr<tandem::Controller<S>> primary;
  tandem::SupervisedController<S> supervised;
  bool is_supervised = false;
  tandem::Controller<S>& top() { return is_supervised ? static_cast<tandem::Controller<S>&>(supervised) : *primary; }
  void reset() {
    top().reset();
    if (is_supervised) supervised.enable();
  }
};

template <typename S>
std::unique_ptr<HostEntry<S>> load_entry(const std::string& root, const std::string& spec) {
  auto h = std::make_unique<HostEntry<S>>();
  const std::size_t plus = spec.find('+');
  h->primary = tandem::io::load_controller<S>(root + "/" + spec.substr(0, plus));
  if (plus != std::string::npos) {
    const std::string sup = root + "/" + spec.substr(plus + 1);
    tandem::io::LoadedSupervisor<S> L = tandem::io::load_supervisor<S>(sup);
    L.params.nominal_dt = S(tandem::fw::kInputPeriod);  // the loop's period, as the generated table sets it
    tandem::Controller<S>* const chain[1] = {h->primary.get()};
    const tandem::Status st = h->supervised.configure(L.params, L.fallback, chain, 1);
    if (!st.ok()) throw std::runtime_error(sup + ": supervisor: " + st.error);
    h->is_supervised = true;
  }
  return h;
}

template <typename S>
std::vector<Row> run_json(HostEntry<S>& h, unsigned idx, S ratio) {
  std::vector<Row> rows;
  tandem::Controller<S>& c = h.top();
  // The same two passes as run_all(): a silent one, then the recorded one after reset(). (A reset
  // keeps what must survive it, e.g. the supervisor's last torque and i^2 t estimate.)
  h.reset();
  for (std::size_t n = 0; n < kInputCount; ++n) (void)c.step(tandem::fw::to_sample<S>(kInputs[n], ratio));
  h.reset();
  for (std::size_t n = 0; n < kInputCount; ++n) {
    const tandem::Command<S> cmd = c.step(tandem::fw::to_sample<S>(kInputs[n], ratio));
    Row r;
    r.ctrl = idx;
    r.seq = kInputs[n].seq;
    r.faults = cmd.faults;
    const S v[kChannels] = {cmd.torque, cmd.ref_angle, cmd.ref_velocity, cmd.raw_angle, cmd.raw_velocity};
    for (int k = 0; k < kChannels; ++k) r.v[k] = static_cast<float>(v[k]);
    rows.push_back(r);
  }
  return rows;
}

long ulp_distance(float a, float b) {
  std::int32_t ia, ib;
  std::memcpy(&ia, &a, 4);
  std::memcpy(&ib, &b, 4);
  if (ia < 0) ia = INT32_MIN - ia;
  if (ib < 0) ib = INT32_MIN - ib;
  return std::labs(static_cast<long>(ia) - static_cast<long>(ib));
}

}  // namespace

int main(int argc, char** argv) {
  std::string compare, root = ".";
  double tol = 1e-5, cpu_hz = 168e6, rate_hz = 1000.0;
  int shift = -1;
  for (int a = 1; a < argc; ++a) {
    const std::string s = argv[a];
    const bool has = a + 1 < argc;
    if (s == "--compare" && has) compare = argv[++a];
    else if (s == "--root" && has) root = argv[++a];
    else if (s == "--tol" && has) tol = std::stod(argv[++a]);
    else if (s == "--icount-shift" && has) shift = std::stoi(argv[++a]);
    else if (s == "--cpu-hz" && has) cpu_hz = std::stod(argv[++a]);
    else if (s == "--rate-hz" && has) rate_hz = std::stod(argv[++a]);
    else {
      std::cerr << "tandem_fwref: unknown or incomplete option " << s << "\n";
      return 2;
    }
  }

  const tandem::fw::Platform pf{&capture, &no_timer, &no_paint, &no_peak, &no_allocs};
  const int host_status = tandem::fw::run_all(pf);
  if (compare.empty()) {
    for (const std::string& l : g_lines) std::cout << l << "\n";
    return host_status;
  }

  int failures = host_status != 0 ? 1 : 0;
  std::map<std::pair<unsigned, std::uint32_t>, Row> host;
  for (const std::string& l : g_lines) {
    Row r;
    if (parse_row(l, r)) host[{r.ctrl, r.seq}] = r;
  }
  std::printf("host float build: %zu controller(s) x %zu samples (input %s)\n", kControllerCount, kInputCount,
              tandem::fw::kInputSource);

  // Scale of each channel per controller, for the tolerance.
  std::vector<std::array<double, kChannels>> scale(kControllerCount);
  for (auto& s : scale) s.fill(1.0);
  for (const auto& [key, r] : host)
    for (int k = 0; k < kChannels; ++k) scale[key.first][k] = std::max(scale[key.first][k], std::fabs(double(r.v[k])));

  // 2 + 3: generated parameters vs the parameter file, float vs double.
  for (std::size_t i = 0; i < kControllerCount; ++i) {
    const auto& e = kControllers[i];
    const std::string path = e.source;
    try {
      auto cf = load_entry<float>(root, e.source);
      const std::vector<Row> rf = run_json<float>(*cf, unsigned(i), e.transmission_ratio);
      std::size_t mismatches = 0;
      for (const Row& r : rf) {
        const auto it = host.find({r.ctrl, r.seq});
        if (it == host.end() || it->second.faults != r.faults || std::memcmp(it->second.v, r.v, sizeof r.v) != 0)
          ++mismatches;
      }
      std::printf("[%zu] %s: generated table vs %s loaded on the host (float): %zu of %zu samples differ%s\n", i,
                  e.name, e.source, mismatches, rf.size(), mismatches == 0 ? " (bit-identical)" : "  <-- FAIL");
      if (mismatches != 0) ++failures;
      auto cd = load_entry<double>(root, e.source);
      const std::vector<Row> rd = run_json<double>(*cd, unsigned(i), double(e.transmission_ratio));
      std::printf("[%zu] %s: host float vs host double, max |diff| per channel:", i, e.name);
      for (int k = 0; k < kChannels; ++k) {
        double m = 0;
        for (std::size_t n = 0; n < rd.size(); ++n) m = std::max(m, std::fabs(double(rf[n].v[k]) - double(rd[n].v[k])));
        std::printf(" %s %.3g;", kChannelNames[k], m);
      }
      std::printf("\n");
    } catch (const std::exception& ex) {
      std::printf("[%zu] %s: cannot load %s: %s  <-- FAIL\n", i, e.name, path.c_str(), ex.what());
      ++failures;
    }
  }

  // 4: firmware output vs host float.
  std::ifstream f(compare);
  if (!f) {
    std::printf("cannot read firmware output %s  <-- FAIL\n", compare.c_str());
    return 1;
  }
  std::map<std::pair<unsigned, std::uint32_t>, Row> fw;
  std::map<unsigned, std::string> timing, configure;
  std::string calibration;
  bool begin = false, end_ok = false;
  std::string line;
  while (std::getline(f, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    Row r;
    if (parse_row(line, r)) fw[{r.ctrl, r.seq}] = r;
    else if (line.rfind("TANDEM-FW begin", 0) == 0) begin = true;
    else if (line == "TANDEM-FW end status=0") end_ok = true;
    else if (line.rfind("K nops=", 0) == 0) calibration = line;
    else if (line.rfind("T ", 0) == 0) timing[unsigned(std::stoul(line.substr(2)))] = line;
    else if (line.rfind("C ", 0) == 0) configure[unsigned(std::stoul(line.substr(2)))] = line;
    else if (line.rfind("TANDEM-FW fault", 0) == 0) std::printf("firmware: %s\n", line.c_str());
  }
  if (!begin || !end_ok) {
    std::printf("firmware output incomplete (begin %s, end status=0 %s)  <-- FAIL\n", begin ? "seen" : "missing",
                end_ok ? "seen" : "missing");
    ++failures;
  }
  if (fw.size() != host.size()) {
    std::printf("firmware printed %zu samples, host %zu  <-- FAIL\n", fw.size(), host.size());
    ++failures;
  }
  if (shift >= 0) {
    // 1000 NOPs must convert back to 1000 instructions, or the instruction counts below mean nothing.
    unsigned long long nops = 0, ticks = 0, over = 0;
    const double tpi = cpu_hz * std::ldexp(1.0, shift) * 1e-9;
    if (std::sscanf(calibration.c_str(), "K nops=%llu ticks=%llu overhead=%llu", &nops, &ticks, &over) == 3) {
      const double got = (double(ticks) - double(over)) / tpi;
      const bool ok = std::fabs(got - double(nops)) <= 0.01 * double(nops);
      std::printf("instruction-count calibration: %llu NOPs measured as %.1f instructions%s\n", nops, got,
                  ok ? "" : "  <-- FAIL (wrong -icount shift or clock?)");
      if (!ok) ++failures;
    } else {
      std::printf("instruction-count calibration line missing  <-- FAIL\n");
      ++failures;
    }
  }
  for (std::size_t i = 0; i < kControllerCount; ++i) {
    std::size_t n = 0, exact = 0, fault_mismatch = 0, out_of_tol = 0, missing = 0;
    double maxd[kChannels] = {};
    long maxulp[kChannels] = {};
    for (const auto& [key, h] : host) {
      if (key.first != i) continue;
      ++n;
      const auto it = fw.find(key);
      if (it == fw.end()) {
        ++missing;
        continue;
      }
      const Row& w = it->second;
      if (w.faults != h.faults) ++fault_mismatch;
      bool same = std::memcmp(w.v, h.v, sizeof h.v) == 0, ok = true;
      for (int k = 0; k < kChannels; ++k) {
        const double d = std::fabs(double(w.v[k]) - double(h.v[k]));
        if (!(d <= tol * scale[i][k])) ok = false;  // also a NaN
        maxd[k] = std::max(maxd[k], d);
        maxulp[k] = std::max(maxulp[k], ulp_distance(w.v[k], h.v[k]));
      }
      exact += same;
      out_of_tol += !ok;
    }
    const bool pass = missing == 0 && fault_mismatch == 0 && out_of_tol == 0;
    std::printf("[%zu] %s: firmware (Cortex-M4F, QEMU) vs host float: %zu samples, %zu bit-identical, %zu fault-bit "
                "mismatches, %zu missing, %zu outside tol=%g x max(1, channel max)%s\n",
                i, kControllers[i].name, n, exact, fault_mismatch, missing, out_of_tol, tol, pass ? "" : "  <-- FAIL");
    for (int k = 0; k < kChannels; ++k)
      std::printf("      %-22s max |fw - host| = %.3g (max %ld ulp), channel max |host| = %.4g\n", kChannelNames[k],
                  maxd[k], maxulp[k], scale[i][k]);
    if (!pass) ++failures;
    if (timing.count(unsigned(i)) && configure.count(unsigned(i))) {
      unsigned steps = 0, sstack = 0, cstack = 0, sallocs = 0, callocs = 0;
      unsigned long long tmin = 0, tmax = 0, sum = 0, over = 0, cticks = 0;
      std::sscanf(timing[unsigned(i)].c_str(), "T %*u steps=%u min=%llu max=%llu sum=%llu overhead=%llu stack=%u allocs=%u",
                  &steps, &tmin, &tmax, &sum, &over, &sstack, &sallocs);
      const std::string& cl = configure[unsigned(i)];
      const std::size_t pos = cl.find(" ticks=");
      if (pos != std::string::npos) std::sscanf(cl.c_str() + pos, " ticks=%llu stack=%u allocs=%u", &cticks, &cstack, &callocs);
      std::printf("      peak stack on the target: step() %u bytes, make() %u bytes; malloc calls: %u in %u "
                  "step()s%s, %u in make()\n",
                  sstack, cstack, sallocs, steps, sallocs == 0 ? "" : "  <-- FAIL (heap in the real-time step)", callocs);
      if (sallocs != 0) ++failures;
      if (shift >= 0 && steps > 0) {
        // One instruction advances the virtual clock by 2^shift ns; SysTick counts cpu_hz of it.
        const double tpi = cpu_hz * std::ldexp(1.0, shift) * 1e-9;
        auto insn = [&](double ticks) { return (ticks - double(over)) / tpi; };
        const double mean = insn(double(sum) / steps);
        std::printf("      instructions per step() (QEMU -icount shift=%d; timer reads, %.0f instructions, removed): "
                    "min %.0f, mean %.0f, max %.0f\n",
                    shift, double(over) / tpi, insn(double(tmin)), mean, insn(double(tmax)));
        for (const double rate : {rate_hz, 100.0}) {
          if (rate != rate_hz && rate_hz == 100.0) continue;
          const double budget = cpu_hz / rate;
          std::printf("      budget at %.0f Hz on %.0f MHz: %.0f cycles per step; mean %.3f %%, max %.3f %% of it at 1 "
                      "cycle per instruction\n",
                      rate, cpu_hz / 1e6, budget, 100.0 * mean / budget, 100.0 * insn(double(tmax)) / budget);
        }
        std::printf("      make() on the target (construction; with TANDEM_FW_CONFIGURE_ON_TARGET also configure(): "
                    "validation, CLME's Riccati iteration in soft double): %.0f instructions (%.2f ms at %.0f MHz, 1 "
                    "cycle per instruction)\n",
                    insn(double(cticks)), 1e3 * insn(double(cticks)) / cpu_hz, cpu_hz / 1e6);
      }
    }
  }
  std::printf("%s\n", failures == 0 ? "FIRMWARE CHECK PASSED" : "FIRMWARE CHECK FAILED");
  return failures == 0 ? 0 : 1;
}
