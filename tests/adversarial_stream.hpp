// Adversarial sample streams for the supervised controllers, and the per-step check of the
// supervisor's guarantee (docs/safety.md): used by the always-on property tests
// (tests/runtime/adversarial_test.cpp, seconds) and by the long command `tandem_adversarial`
// (tests/adversarial_main.cpp, >= 1e8 samples).
//
// A stream is a gait-like base signal (sound hip and knee with velocities and accelerations,
// prosthetic thigh, stance/swing load cell, knee motor encoder) at a nominal rate, with episodes of
// bad input drawn at random: late samples (a stalled clock, up to seconds), one sample stamped late,
// repeated samples, reversed and jittered timestamps, bursts of near-identical timestamps, NaN/Inf
// in any channel (timestamp included), out-of-range and huge values, frozen channels, encoder spikes,
// joint velocities far above the supervisor's limit, skipped and garbage sequence numbers, stuck
// load cells, estop pulses; and the lifecycle requests (enable, disable, clear, reset) at random.
//
// The check, on every step: the torque is finite, |torque| <= torque_limit and
// |torque - previous torque| <= torque_rate_limit x nominal_dt, where nominal_dt = 1 / rate is the
// loop's period (never the samples' timestamps). The one exception is the step in which an
// emergency stop is first seen (the supervisor was not in estop before the step): the torque may
// drop to zero, so there |torque| <= torque_rate_limit x nominal_dt is checked instead.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "tandem/core/supervised_controller.hpp"

namespace tandem::adversarial {

enum class Action { kNone, kEnable, kDisable, kClear, kReset };

struct StreamSample {
  Sample<double> in;
  Action action = Action::kNone;
};

/// What a stream did and what the check found.
struct Counts {
  std::uint64_t samples = 0;
  std::uint64_t rate_violations = 0;   ///< |d torque| > torque_rate_limit x nominal_dt (estop onset excepted)
  std::uint64_t onset_violations = 0;  ///< estop onset with |torque| > torque_rate_limit x nominal_dt
  std::uint64_t limit_violations = 0;  ///< |torque| > torque_limit
  std::uint64_t non_finite = 0;        ///< torque NaN or Inf
  double max_step_excess = 0;          ///< N m, largest |d torque| - allowance over the violating steps
  double max_step = 0;                 ///< N m, largest |d torque| outside estop onsets
  // coverage: the stream reached the cases the guarantee is about
  std::uint64_t estop_onsets = 0;
  std::uint64_t late_samples = 0;      ///< timestamp more than 1.5 nominal periods after the previous one
  std::uint64_t active_steps = 0;      ///< supervisor in soft start, active or fade-out after the step
  std::uint64_t faulted_steps = 0;     ///< supervisor faulted after the step
  std::uint64_t latches = 0;           ///< transitions into the faulted mode
  std::uint64_t latches_above_10nm = 0;  ///< latches while |torque| was above 10 N m
  std::uint64_t rate_limited = 0;      ///< steps with kFaultTorqueRateLimited
  std::uint64_t fallbacks = 0;         ///< steps with kFaultFallback

  std::uint64_t violations() const { return rate_violations + onset_violations + limit_violations + non_finite; }
  void add(const Counts& o) {
    samples += o.samples;
    rate_violations += o.rate_violations;
    onset_violations += o.onset_violations;
    limit_violations += o.limit_violations;
    non_finite += o.non_finite;
    max_step_excess = std::max(max_step_excess, o.max_step_excess);
    max_step = std::max(max_step, o.max_step);
    estop_onsets += o.estop_onsets;
    late_samples += o.late_samples;
    active_steps += o.active_steps;
    faulted_steps += o.faulted_steps;
    latches += o.latches;
    latches_above_10nm += o.latches_above_10nm;
    rate_limited += o.rate_limited;
    fallbacks += o.fallbacks;
  }
};

/// The first violating step of a run, for a test's message.
struct Violation {
  bool seen = false;
  std::uint64_t step = 0;
  double prev = 0, torque = 0, allowance = 0, t = 0, t_prev = 0;
  std::uint32_t faults = 0;
  int mode_before = 0, mode_after = 0;
  bool estop_onset = false;
};

/// A seeded adversarial sample stream at a nominal rate for a joint with the given transmission ratio.
class Stream {
 public:
  enum Kind {
    kNone = 0, kStall, kLateStamp, kRepeat, kReverse, kJitter, kBurst, kNanTime, kNanChannel, kHuge,
    kFrozen, kSpike, kFastJoint, kSeqSkip, kSeqGarbage, kEstop, kLoadStuck, kBeyondStops, kKindCount
  };

  Stream(std::uint64_t seed, double rate_hz, double gear_ratio) : rng_(seed), period_(1.0 / rate_hz), gear_(gear_ratio) {
    stride_ = uni(0.9, 1.4);
    amp_ = uni(0.3, 0.6);
    t_ = uni(0.0, 5.0);
  }

  StreamSample next() {
    StreamSample out;
    // ---- episode -----------------------------------------------------------------------------------
    if (left_ <= 0) {
      kind_ = kNone;
      if (uni(0, 1) < 0.01) {
        kind_ = static_cast<Kind>(pick(1, kKindCount - 1));
        left_ = kind_ == kEstop ? pick(1, 200) : pick(1, 40);
        if (kind_ == kStall || kind_ == kLateStamp || kind_ == kSpike || kind_ == kSeqSkip) left_ = 1;
        channel_ = pick(0, 10);
        frozen_ = last_;
        huge_ = (uni(0, 1) < 0.5 ? -1.0 : 1.0) * std::pow(10.0, uni(0, 8));
      }
    }
    --left_;
    // ---- clock -------------------------------------------------------------------------------------
    double step = period_;
    if (kind_ == kStall) step = uni(0, 1) < 0.8 ? period_ * uni(1.05, 60.0) : uni(0.05, 2.0);
    if (kind_ == kBurst) step = period_ * 1e-6;
    t_ += step;
    phase_ += 2.0 * kPi<double> / stride_ * step;
    ++seq_;

    // ---- base gait signal ----------------------------------------------------------------------------
    const double w = 2.0 * kPi<double> / stride_, ph = phase_;
    Sample<double>& s = out.in;
    s.t = t_;
    s.seq = seq_;
    s.human_angle[0] = amp_ * std::sin(ph);
    s.human_velocity[0] = amp_ * w * std::cos(ph);
    s.human_accel[0] = -amp_ * w * w * std::sin(ph);
    s.human_angle[1] = 0.6 + 0.5 * std::sin(ph - 1.0);
    s.human_velocity[1] = 0.5 * w * std::cos(ph - 1.0);
    s.human_accel[1] = -0.5 * w * w * std::sin(ph - 1.0);
    s.thigh_angle = 0.1 + amp_ * std::sin(ph + kPi<double>);
    const double frac = ph / (2.0 * kPi<double>) - std::floor(ph / (2.0 * kPi<double>));
    s.load_fz = frac < 0.6 ? 700.0 * std::sin(frac / 0.6 * kPi<double>) + 50.0 : uni(-5, 5);
    double knee = 0.6 + 0.55 * std::sin(ph - 1.2), knee_v = 0.55 * w * std::cos(ph - 1.2);
    if (kind_ == kBeyondStops) {  // sweeps past both end stops (-5 and 120 deg)
      knee = 0.95 + 1.25 * std::sin(ph - 1.2);
      knee_v = 1.25 * w * std::cos(ph - 1.2);
    }
    if (kind_ == kFastJoint) knee_v *= uni(3.0, 8.0);
    s.motor_angle = knee * gear_;
    s.motor_velocity = knee_v * gear_;

    // ---- bad input -------------------------------------------------------------------------------------
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    switch (kind_) {
      case kLateStamp: s.t = t_ + period_ * uni(1.05, 60.0); break;
      case kRepeat: s = last_; break;
      case kReverse: s.t = t_ - uni(period_ * 0.01, 0.5); break;
      case kJitter: s.t = t_ + period_ * uni(-0.9, 0.9); break;
      case kNanTime: s.t = uni(0, 1) < 0.5 ? nan : (uni(0, 1) < 0.5 ? inf : -inf); break;
      case kNanChannel: *channel(s, channel_) = uni(0, 1) < 0.5 ? nan : (uni(0, 1) < 0.5 ? inf : -inf); break;
      case kHuge: *channel(s, channel_) = huge_; break;
      case kFrozen:
        if (channel_ < 5) {
          const double tt = s.t;
          const std::uint32_t q = s.seq;
          s = frozen_;
          s.t = tt;
          s.seq = q;
        } else {
          *channel(s, channel_) = *channel(frozen_, channel_);
        }
        break;
      case kSpike: s.motor_angle += uni(-3.0, 3.0) * gear_; break;
      case kSeqSkip: seq_ += static_cast<std::uint32_t>(pick(1, 20)); s.seq = seq_; break;
      case kSeqGarbage: s.seq = static_cast<std::uint32_t>(rng_()); break;
      case kEstop: s.estop = true; break;
      case kLoadStuck: s.load_fz = channel_ < 5 ? frozen_.load_fz : (channel_ < 8 ? 5000.0 : -2000.0); break;
      default: break;
    }
    if (kind_ != kEstop && uni(0, 1) < 0.0005) s.estop = true;  // single-sample estop glitches
    last_ = s;

    // ---- lifecycle requests ------------------------------------------------------------------------
    const double u = uni(0, 1);
    if (u < 0.01)
      out.action = Action::kEnable;
    else if (u < 0.0105)
      out.action = Action::kDisable;
    else if (u < 0.0205)
      out.action = Action::kClear;
    else if (u < 0.0207)
      out.action = Action::kReset;
    return out;
  }

  double period() const { return period_; }

 private:
  double uni(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  int pick(int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng_); }
  static double* channel(Sample<double>& s, int c) {
    switch (c) {
      case 0: return &s.human_angle[0];
      case 1: return &s.human_angle[1];
      case 2: return &s.human_velocity[0];
      case 3: return &s.human_velocity[1];
      case 4: return &s.human_accel[1];
      case 5: return &s.thigh_angle;
      case 6: return &s.load_fz;
      case 7: return &s.motor_angle;
      case 8: return &s.motor_velocity;
      case 9: return &s.t;
      default: return &s.motor_velocity;
    }
  }

  std::mt19937_64 rng_;
  double period_, gear_;
  double stride_ = 1.1, amp_ = 0.4;
  double t_ = 0, phase_ = 0;
  std::uint32_t seq_ = 0;
  Kind kind_ = kNone;
  int left_ = 0, channel_ = 0;
  double huge_ = 0;
  Sample<double> last_, frozen_;
};

/// The per-step check of the guarantee. `nominal_dt`: the loop's period (1 / rate).
struct Checker {
  double torque_limit = 0, torque_rate_limit = 0, nominal_dt = 0;
  double prev = 0;  ///< the last command torque (a fresh supervisor starts from 0)
  double t_prev = 0;
  std::uint64_t step = 0;

  /// Checks one step: `mode_before` is the supervisor's mode just before the step (after any
  /// lifecycle request), `in` the sample, `torque`/`faults`/`mode_after` what the step produced.
  void check(Counts& k, Violation* first, SupervisorMode mode_before, const Sample<double>& in, double torque,
             std::uint32_t faults, SupervisorMode mode_after) {
    ++k.samples;
    const double allow = torque_rate_limit * nominal_dt;
    const double eps = 1e-9 * (1.0 + allow + std::fabs(prev));
    const bool onset = in.estop && mode_before != SupervisorMode::kEstop;
    bool bad = false;
    if (!std::isfinite(torque)) {
      ++k.non_finite;
      bad = true;
    } else {
      if (std::fabs(torque) > torque_limit * (1.0 + 1e-12)) {
        ++k.limit_violations;
        bad = true;
      }
      if (onset) {
        ++k.estop_onsets;
        if (std::fabs(torque) > allow + eps) {
          ++k.onset_violations;
          bad = true;
        }
      } else {
        const double d = std::fabs(torque - prev);
        k.max_step = std::max(k.max_step, d);
        if (d > allow + eps) {
          ++k.rate_violations;
          k.max_step_excess = std::max(k.max_step_excess, d - allow);
          bad = true;
        }
      }
    }
    if (bad && first && !first->seen) {
      first->seen = true;
      first->step = step;
      first->prev = prev;
      first->torque = torque;
      first->allowance = allow;
      first->t = in.t;
      first->t_prev = t_prev;
      first->faults = faults;
      first->mode_before = static_cast<int>(mode_before);
      first->mode_after = static_cast<int>(mode_after);
      first->estop_onset = onset;
    }
    if (std::isfinite(in.t) && std::isfinite(t_prev) && in.t - t_prev > 1.5 * nominal_dt) ++k.late_samples;
    if (mode_after == SupervisorMode::kSoftStart || mode_after == SupervisorMode::kActive ||
        mode_after == SupervisorMode::kFadeOut)
      ++k.active_steps;
    if (mode_after == SupervisorMode::kFaulted) ++k.faulted_steps;
    if (mode_after == SupervisorMode::kFaulted && mode_before != SupervisorMode::kFaulted) {
      ++k.latches;
      if (std::fabs(prev) > 10.0) ++k.latches_above_10nm;
    }
    if (faults & kFaultTorqueRateLimited) ++k.rate_limited;
    if (faults & kFaultFallback) ++k.fallbacks;
    prev = std::isfinite(torque) ? torque : prev;
    if (std::isfinite(in.t)) t_prev = in.t;
    ++step;
  }
};

/// A copy of the parameter file `path` in `dir` that declares control_rate_range [lo, hi]: the
/// streams run the presets at every rate, and the runtime refuses a rate the file does not declare.
inline std::string with_rate_range(const std::string& path, const std::filesystem::path& dir, double lo, double hi) {
  std::ifstream f(path);
  nlohmann::json j = nlohmann::json::parse(f);
  j["control_rate_range"] = {lo, hi};
  const std::filesystem::path out = dir / ("wide_" + std::filesystem::path(path).filename().string());
  std::ofstream(out) << j.dump(2) << "\n";
  return out.string();
}

/// Runs `n` samples of `g` through a supervised controller (enabled first) and checks every step.
inline void run(SupervisedController<double>& c, Stream& g, std::uint64_t n, double nominal_dt, Counts& k,
                Violation* first = nullptr) {
  Checker ck;
  ck.torque_limit = double(c.supervisor_params().torque_limit);
  ck.torque_rate_limit = double(c.supervisor_params().torque_rate_limit);
  ck.nominal_dt = nominal_dt;
  ck.prev = double(c.supervisor().torque_prev);
  c.enable();
  for (std::uint64_t i = 0; i < n; ++i) {
    const StreamSample x = g.next();
    switch (x.action) {
      case Action::kNone: break;
      case Action::kEnable: c.enable(); break;
      case Action::kDisable: c.disable(); break;
      case Action::kClear: c.request_clear(); break;
      case Action::kReset: c.reset(); break;
    }
    const SupervisorMode before = c.supervisor().mode;
    const Command<double> cmd = c.step(x.in);
    ck.check(k, first, before, x.in, cmd.torque, cmd.faults, c.supervisor().mode);
  }
}

}  // namespace tandem::adversarial
