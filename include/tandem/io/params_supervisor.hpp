// The "supervisor" block of a parameter file (docs/safety.md, "Parameter file block").
//
// Units are in the field names, in the papers' units: deg, deg/s, deg/s^2, N m, N m/s, N m/deg,
// N m/(deg/s), A, N m/A, s. Every field is optional (defaults: SupervisorParams / FallbackParams,
// the MLCM hardware of paper 2); an unknown field is an error (a typo in a safety limit must not be
// silently ignored). After conversion to SI, SupervisorParams::validate() and FallbackParams::validate()
// run; any problem is a ParamError "<file>: field supervisor.<name>: expected ..., got ...".
//
//   "supervisor": {
//     "angle_min_deg": -5, "angle_max_deg": 120, "soft_zone_deg": 5, "torque_limit_nm": 110,
//     "torque_rate_limit_nm_s": 2000, "velocity_limit_deg_s": 573, "safe_state": "damping",
//     "estop_action": "zero_torque", ...,
//     "fallback": { "fallback_time_s": 0.1, "transition_rate_nm_s": 200, "hot_standby": true,
//                   "input_faults": ["non_finite_input", "stale_input", ...] }
//   }
#pragma once

#include <string>

#include "tandem/core/supervised_controller.hpp"
#include "tandem/core/supervisor.hpp"
#include "tandem/io/errors.hpp"

namespace tandem::io {

template <typename S>
struct LoadedSupervisor {
  SupervisorParams<S> params;  ///< SI, validated
  FallbackParams<S> fallback;  ///< validated
};

/// Reads the "supervisor" block of a JSON file (a controller parameter file or a file of its own).
template <typename S>
LoadedSupervisor<S> load_supervisor(const std::string& path);

/// The same from JSON text; `name` stands for the file name in messages.
template <typename S>
LoadedSupervisor<S> parse_supervisor(const std::string& json_text, const std::string& name);

}  // namespace tandem::io
