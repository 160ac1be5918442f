// One small interface for every knee controller (CLME, MLCM, FSM impedance, and later ones), so
// replay, simulation, benchmarks and the runtime treat them alike (DESIGN.md, example 10).
//
// Lifecycle: construct from configured (validated) parameters -> reset() (activate) -> step() at the
// control rate (real-time safe: no heap, no exceptions, no clock) -> destroy.
#pragma once

#include "tandem/core/clme.hpp"
#include "tandem/core/fsm.hpp"
#include "tandem/core/types.hpp"

namespace tandem {

template <typename S>
class Controller {
 public:
  virtual ~Controller() = default;
  virtual const char* name() const = 0;
  /// Back to the initial state (activation). Keeps the parameters.
  virtual void reset() = 0;
  /// One control step for one sensor sample.
  [[nodiscard]] virtual Command<S> step(const Sample<S>& in) = 0;
  virtual const FaultCounters& counters() const = 0;
  /// Stiffness and damping of the joint torque law of the last step (joint_controller.hpp); invalid
  /// for a controller that has none. Real-time safe.
  virtual JointGains<S> gains() const { return {}; }
};

/// CLME estimator + Kalman filter + joint position controller behind the common interface.
template <typename S>
class ClmeController final : public Controller<S> {
 public:
  /// `configured` must have passed ClmeParams::configure().
  explicit ClmeController(const ClmeParams<S>& configured) : params_(configured) {}
  const char* name() const override { return "clme"; }
  void reset() override { clme_reset(state_); }
  Command<S> step(const Sample<S>& in) override { return clme_step(params_, state_, in); }
  const FaultCounters& counters() const override { return state_.counters; }
  JointGains<S> gains() const override { return gains_of(params_.joint); }
  const ClmeParams<S>& params() const { return params_; }
  const ClmeState<S>& state() const { return state_; }

 private:
  ClmeParams<S> params_;
  ClmeState<S> state_;
};

/// Finite-state-machine impedance controller of the knee (paper 2's FSMIC benchmark) behind the
/// common interface.
template <typename S>
class FsmController final : public Controller<S> {
 public:
  /// `configured` must have passed FsmParams::configure().
  explicit FsmController(const FsmParams<S>& configured) : params_(configured) {}
  const char* name() const override { return "fsm"; }
  void reset() override { fsm_reset(state_); }
  Command<S> step(const Sample<S>& in) override { return fsm_step(params_, state_, in); }
  const FaultCounters& counters() const override { return state_.counters; }
  /// The current phase's impedance (its damping-only twin drives the knee only while the angle is unusable).
  JointGains<S> gains() const override { return gains_of(params_.phase_joint[state_.phase]); }
  const FsmParams<S>& params() const { return params_; }
  const FsmState<S>& state() const { return state_; }

 private:
  FsmParams<S> params_;
  FsmState<S> state_;
};

}  // namespace tandem
