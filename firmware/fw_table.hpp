// What the firmware runs: a recorded input stream and a table of configured controllers, both compiled
// into the image by a generated source (tandem_fwgen writes it on the host from parameter files and a
// recorded CSV; docs/firmware.md). The target does no file I/O and no JSON parsing.
//
// The same generated source and the same run loop (run.hpp) are compiled for the Cortex-M4F image and
// for the host reference program, so the two print comparable outputs for the same inputs.
#pragma once

#include <cstddef>
#include <cstdint>

#include "tandem/core/controller.hpp"
#include "tandem/core/types.hpp"

namespace tandem::fw {

/// One recorded sample in SI units (compact: the full Sample<float> is built from it at run time).
struct InputRecord {
  float t;                  ///< s
  std::uint32_t seq;        ///< consecutive
  float human_angle[2];     ///< rad, sound hip, sound knee (flexion positive)
  float human_velocity[2];  ///< rad/s, central differences of the angles
  float thigh_angle;        ///< rad, prosthetic-side hip joint angle (MLCM input)
  float load_fz;            ///< N, prosthetic-side axial load (synthetic: stance from the gait events)
  float knee_angle;         ///< rad, recorded prosthetic-side knee (stands in for the joint encoder)
  float knee_velocity;      ///< rad/s
};

/// One controller of the table. `make` fills the controller's parameters (generated, SI, float;
/// the derived fields precomputed on the host, or derived by configure() on the target with
/// TANDEM_FW_CONFIGURE_ON_TARGET) and constructs the controller in static storage (no heap); a
/// supervised entry also constructs the SupervisedController around it. On an error it returns
/// nullptr and sets `status`.
struct ControllerEntry {
  const char* name;    ///< "<method>/<preset name>", "+supervisor" for a supervised entry
  const char* source;  ///< parameter file(s) the entry was generated from: "ctrl.json" or "ctrl.json+sup.json"
  Controller<float>* (*make)(Status& status);
  void (*start)(Controller<float>& c);  ///< after every reset() (supervised: enable()); nullptr: nothing
  float transmission_ratio;  ///< motor rad per joint rad: motor encoder = knee_angle * ratio
};

// Defined by the generated source.
extern const InputRecord kInputs[];
extern const std::size_t kInputCount;
extern const ControllerEntry kControllers[];
extern const std::size_t kControllerCount;
extern const char* const kInputSource;  ///< recorded file the stream was generated from
/// s, the stream's sample period (median interval): the loop period of the supervised entries (their
/// supervisor's nominal_dt, as the runtime sets it from the control rate)
extern const float kInputPeriod;

}  // namespace tandem::fw
