// Finite-state-machine impedance controller (FSMIC) of the knee: the benchmark controller of
// paper 2 (Lv et al. 2024, Sec. I, IV, V; its details are in the paper's Supplementary S.II, which
// this project does not have). Four phases, each with its own impedance about an equilibrium angle:
//     tau = -k_p (theta - theta_eq,p) - b_p dtheta        (p = current phase)
// computed by THE joint controller (joint_controller.hpp) with kp = k_p, kd = b_p, ref = theta_eq,p,
// ref_velocity = 0, and its torque limit. The knee angle comes from the motor encoder through the
// transmission ratio (joint_from_motor); the load from Sample::load_fz minus the off-ground
// calibration value Fz0 (load_offset), so every load threshold is relative to the unloaded leg.
//
// Phases and transitions (docs/fsm.md has the table, defaults and their sources). F = load_fz - Fz0,
// theta/dtheta = knee angle/velocity (flexion positive), t_in = time in the current phase:
//   0 early stance (ES)    -> 1 LS   if t_in >= min_time[ES] AND F >= es_ls_load AND dtheta <= es_ls_velocity
//   1 late stance (LS)     -> 2 SF   if t_in >= min_time[LS] AND F <= toe_off_load
//   2 swing flexion (SF)   -> 0 ES   if t_swing >= swing_timeout                       (fault: heel strike missing)
//                          -> 0 ES   if t_in >= min_time[SF] AND contact
//                          -> 3 SE   if t_in >= min_time[SF] AND theta >= sf_se_angle AND dtheta <= sf_se_velocity
//   3 swing extension (SE) -> 0 ES   if t_swing >= swing_timeout                       (fault: heel strike missing)
//                          -> 0 ES   if t_in >= min_time[SE] AND (contact OR theta <= se_es_angle)
// where contact = "F >= heel_strike_load, and F was below heel_strike_load at some sample since
// this swing began" (level, not edge: a contact during the minimum time is not lost), t_swing = time
// since entering SF. Semantics: comparisons are inclusive; rows of one phase are tried top to bottom
// and the first that holds wins; at most one transition per step; the new phase's impedance is used
// in the same step; the phase entry time is the timestamp of the sample that caused the transition.
// A condition that needs a channel which is unusable in this step (load faulty, angle or velocity
// non-finite/out of range) is false. Nothing is evaluated on a sample whose time is not usable.
//
// Bad input (each raises a fault bit and has a defined behaviour; never a NaN, never an unbounded
// torque; docs/fsm.md):
//  - time non-finite: kFaultNonFiniteInput; time repeated or backwards: kFaultTimeNonMonotonic. The
//    torque is still computed from this sample, no transition is evaluated, the internal clock does
//    not move. A backwards jump re-anchors the time base (a restarted clock is followed after one
//    flagged sample). A gap > max_dt or a missing sequence number: kFaultStaleInput; the internal
//    clock then advances by at most max_dt.
//  - load non-finite (kFaultNonFiniteInput), outside [load_min, load_max], changing faster than
//    load_rate_max, or frozen within load_stuck_band for load_stuck_time (all kFaultLoadCellStuck):
//    the load is ignored (kFaultLoadCellStuck every step it is ignored) until it has been plausible
//    for load_recover_time AND has moved out of the stuck band. Ignored load makes every load
//    condition false: the FSM can still leave swing by angle (SF -> SE -> ES) or by the swing
//    timeout, and then stays in stance (the stiff phases) until the load is usable again.
//  - knee angle non-finite or outside [angle_min, angle_max] (kFaultNonFiniteInput /
//    kFaultInputOutOfRange): damping only, tau = -b_p dtheta, with kFaultSafeState; if the velocity
//    is unusable too, tau = 0 with kFaultSafeState.
//  - estop: tau = 0, kFaultEstop.
#pragma once

#include "tandem/core/joint_controller.hpp"
#include "tandem/core/types.hpp"

namespace tandem {

enum FsmPhase : int {
  kFsmEarlyStance = 0,
  kFsmLateStance = 1,
  kFsmSwingFlexion = 2,
  kFsmSwingExtension = 3,
};
inline constexpr int kFsmPhaseCount = 4;

/// Name of a phase as in parameter files ("early_stance", ...); "unknown" otherwise. Static storage.
const char* fsm_phase_name(int phase);

/// Impedance of one phase (SI).
template <typename S>
struct FsmImpedance {
  S stiffness = S(0);    ///< N m/rad, >= 0
  S damping = S(0);      ///< N m s/rad, >= 0
  S equilibrium = S(0);  ///< rad, knee flexion positive
};

/// FSMIC parameters. Defaults (in SI): the impedances and the angle/velocity thresholds of the Open
/// Source Leg library's FSM walking example (neurobionics/opensourceleg, fsm_walking_python_controller.py,
/// the software of paper 2's ref. [6]); the load thresholds of that example as fractions of body weight
/// evaluated for the 75 kg design subject of paper 2 (Sec. II-A); the heel-strike load of paper 2
/// (Sec. III-A.2: Fz0 + 50 N); torque limit and transmission of paper 2's knee (Sec. II-A). Minimum
/// times, timeout and plausibility limits are this project's engineering choices. See docs/fsm.md.
template <typename S>
struct FsmParams {
  FsmImpedance<S> phase[kFsmPhaseCount] = {
      {S(99.372), S(3.180), deg2rad(S(5))},   // early stance      (OSL example)
      {S(99.372), S(1.272), deg2rad(S(8))},   // late stance       (OSL example)
      {S(39.749), S(0.063), deg2rad(S(60))},  // swing flexion     (OSL example; paper 2: fixed 60 deg)
      {S(15.899), S(3.816), deg2rad(S(5))},   // swing extension   (OSL example)
  };

  // Transitions (loads relative to Fz0).
  S es_ls_load = S(183.9);           ///< N, ES -> LS: load at or above (OSL 0.25 BW, 75 kg)
  S es_ls_velocity = S(0);           ///< rad/s, ES -> LS: knee velocity at or below (no longer flexing; own)
  S toe_off_load = S(110.4);         ///< N, LS -> SF: load at or below (OSL 0.15 BW, 75 kg)
  S sf_se_angle = deg2rad(S(50));    ///< rad, SF -> SE: knee angle at or above (OSL)
  S sf_se_velocity = S(3);           ///< rad/s, SF -> SE: knee velocity at or below (OSL)
  S heel_strike_load = S(50);        ///< N, SF/SE -> ES contact (paper 2 Sec. III-A.2)
  S se_es_angle = deg2rad(S(30));    ///< rad, SE -> ES: knee angle at or below (OSL)
  S min_time[kFsmPhaseCount] = {S(0.05), S(0.05), S(0.05), S(0.05)};  ///< s, >= 0 (own)
  S swing_timeout = S(1.5);          ///< s, SF+SE longer than this: back to ES (own)

  // Load cell.
  S load_offset = S(0);              ///< N, Fz0: reading with the prosthesis off the ground
  S load_min = S(-1000);             ///< N, raw reading below: implausible (own)
  S load_max = S(3000);              ///< N, raw reading above: saturated / implausible (own, 4 BW)
  S load_rate_max = S(50000);        ///< N/s, faster change: implausible jump (own)
  S load_stuck_band = S(0.01);       ///< N, readings within this band count as unchanged (own)
  S load_stuck_time = S(0.5);        ///< s, unchanged this long: frozen; 0 disables the check (own)
  S load_recover_time = S(0.1);      ///< s, plausible and moving this long before the load is used again

  // Knee plausibility and time.
  S angle_min = deg2rad(S(-10));     ///< rad (paper 2 knee range -5..120 deg, with margin)
  S angle_max = deg2rad(S(130));     ///< rad
  S velocity_abs_max = S(20);        ///< rad/s (about 1150 deg/s)
  S max_dt = S(0.05);                ///< s, a larger gap is stale input

  /// torque_limit and transmission_ratio are used; kp/kd are set per phase by configure().
  JointControllerParams<S> joint{S(0), S(0), S(110), S(50)};

  // Derived by configure(): one joint controller per phase (kp = k, kd = b) and its damping-only twin.
  JointControllerParams<S> phase_joint[kFsmPhaseCount];
  JointControllerParams<S> damping_joint[kFsmPhaseCount];

  /// Validates every field (messages name the parameter-file field) and derives the per-phase joint
  /// controllers. Call once before use.
  Status configure();
};

template <typename S>
struct FsmState {
  int phase = kFsmEarlyStance;
  S clock = S(0);             ///< s, internal monotonic time (sum of accepted dt)
  S phase_start = S(0);       ///< s, clock at entry of the current phase
  S swing_start = S(0);       ///< s, clock at entry of swing flexion
  bool swing_unloaded = false;  ///< load was below heel_strike_load since this swing began
  bool unloaded = false;        ///< load below heel_strike_load since the last heel strike (diagnostic edge)
  // time base
  S t_prev = S(0);
  std::uint32_t seq_prev = 0;
  bool has_prev = false;
  // load monitor
  bool has_load = false;      ///< a finite, in-range reading has been seen
  S load_last = S(0);         ///< N, last finite in-range raw reading
  S load_last_clock = S(0);   ///< s, its clock
  S load_anchor = S(0);       ///< N, reference of the stuck-band check
  bool load_anchor_valid = false;
  S load_frozen_time = S(0);  ///< s, time within the stuck band
  bool load_latched = false;  ///< load is being ignored
  bool load_moved = false;    ///< left the stuck band since the latch
  S load_ok_time = S(0);      ///< s, plausible time since the latch
  std::uint32_t transitions = 0;
  FaultCounters counters;
};

/// One control step. Real-time safe: no heap, no exceptions, no clock.
template <typename S>
[[nodiscard]] Command<S> fsm_step(const FsmParams<S>& p, FsmState<S>& s, const Sample<S>& in);

template <typename S>
void fsm_reset(FsmState<S>& s) {
  s = FsmState<S>{};
}

extern template struct FsmParams<float>;
extern template struct FsmParams<double>;

}  // namespace tandem
