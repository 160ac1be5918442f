// Fault bits in the summaries of runs (`tandem run`, `tandem sim`, `tandem replay`, tandem.simulate):
// each raised bit by its name from the core's table (tandem::fault_name, include/tandem/core/types.hpp)
// with the number of steps it was raised in, as text and as JSON; never a raw bitmask alone.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "tandem/core/types.hpp"

namespace tandem::eval {

/// The names of the bits of a mask, "heel_strike_missing, load_cell_stuck" ("none" for 0).
inline std::string fault_mask_names(std::uint32_t mask) {
  std::string s;
  for (int b = 0; b < kFaultBitCount; ++b)
    if (mask & (1u << b)) s += (s.empty() ? "" : ", ") + std::string(fault_name(1u << b));
  if (mask >> kFaultBitCount) s += (s.empty() ? "" : ", ") + std::string("unknown bits");
  return s.empty() ? "none" : s;
}

/// FaultCounters from a per-step column of fault masks (a run record's "faults" column).
template <typename Column>
FaultCounters fault_counters_of(const Column& masks) {
  FaultCounters c;
  for (Eigen::Index i = 0; i < masks.size(); ++i) c.record(static_cast<std::uint32_t>(masks(i)));
  return c;
}

/// "faults: 7466 of 9926 steps with a fault bit: heel_strike_missing 7466 (75.2 %), ..." or
/// "faults: none in 9926 steps".
inline std::string fault_summary_text(const FaultCounters& c) {
  char b[160];
  if (c.faulty_steps == 0) {
    std::snprintf(b, sizeof b, "faults: none in %llu steps", static_cast<unsigned long long>(c.steps));
    return b;
  }
  std::snprintf(b, sizeof b, "faults: %llu of %llu steps with a fault bit:", static_cast<unsigned long long>(c.faulty_steps),
                static_cast<unsigned long long>(c.steps));
  std::string s = b;
  bool first = true;
  for (int k = 0; k < kFaultBitCount; ++k) {
    if (!c.count[k]) continue;
    std::snprintf(b, sizeof b, "%s %s %u (%.1f %%)", first ? "" : ",", fault_name(1u << k), c.count[k],
                  100.0 * c.count[k] / static_cast<double>(c.steps ? c.steps : 1));
    s += b;
    first = false;
  }
  return s;
}

/// {"steps": N, "faulty_steps": n, "fired": [{"name", "bit", "mask", "steps"}, ...]} (fired bits only,
/// lowest bit first).
inline nlohmann::json fault_summary_json(const FaultCounters& c) {
  nlohmann::json fired = nlohmann::json::array();
  for (int k = 0; k < kFaultBitCount; ++k)
    if (c.count[k])
      fired.push_back({{"name", fault_name(1u << k)}, {"bit", k}, {"mask", 1u << k}, {"steps", c.count[k]}});
  return {{"steps", c.steps}, {"faulty_steps", c.faulty_steps}, {"fired", fired}};
}

/// The core's whole table: {"non_finite_input": 1, "input_out_of_range": 2, ...} (name -> mask), so a
/// reader of a "faults" column can decode it.
inline nlohmann::json fault_bit_table_json() {
  nlohmann::json t = nlohmann::json::object();
  for (int k = 0; k < kFaultBitCount; ++k) t[fault_name(1u << k)] = 1u << k;
  return t;
}

}  // namespace tandem::eval
