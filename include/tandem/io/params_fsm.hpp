// Parameter files of the FSM impedance controller ("method": "fsm"; docs/fsm.md, section "Parameter
// file"). Paper units by default: angles in deg, velocities in deg/s, stiffness in N m/deg, damping in
// N m s/deg, loads in N relative to the off-ground reading Fz0, times in s. Loading converts to SI and
// validates every field; any problem is a ParamError naming the file and the field.
#pragma once

#include <string>

#include "tandem/core/fsm.hpp"
#include "tandem/io/params.hpp"

namespace tandem::io {

template <typename S>
struct LoadedFsm {
  FsmParams<S> params;  ///< configured (validated, per-phase joint controllers derived), SI
  ParamInfo info;
};

template <typename S>
LoadedFsm<S> load_fsm(const std::string& path);

}  // namespace tandem::io
