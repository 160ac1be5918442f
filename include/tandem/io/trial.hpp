// One recorded gait trial, as every reader of tandem::io produces it (CSV with a column map,
// OpenSim .mot/.sto, C3D): a time vector in s, named joint channels in SI with their side, gait
// events, analog channels at their own rate, and metadata (docs/data_formats.md).
//
// Conventions of the channels (after the column map's unit and sign are applied):
//   angles in rad, flexion positive (hip: thigh forward of the pelvis; knee: flexed; ankle:
//   dorsiflexion); pelvis_tilt positive in the same sense as hip flexion (posterior tilt, OpenSim's
//   `pelvis_tilt`); thigh = thigh inclination to the vertical, flexion positive. Velocities in rad/s,
//   forces in N (vertical ground reaction force positive upwards).
//
// Plain data and inline look-ups, so that tandem::fit's gait tools can use it without linking
// tandem::io (only validate() lives in src/io/trial.cpp).
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "tandem/io/errors.hpp"

namespace tandem::io {

enum class Side { kLeft, kRight, kNone };
/// kGrf: a vertical ground reaction force (quantity kForce); kThigh: thigh inclination to the vertical.
enum class Joint { kHip, kKnee, kAnkle, kPelvisTilt, kThigh, kGrf };
enum class Quantity { kAngle, kVelocity, kForce };

inline const char* to_string(Side s) { return s == Side::kLeft ? "left" : s == Side::kRight ? "right" : "none"; }
inline const char* to_string(Joint j) {
  switch (j) {
    case Joint::kHip: return "hip";
    case Joint::kKnee: return "knee";
    case Joint::kAnkle: return "ankle";
    case Joint::kPelvisTilt: return "pelvis_tilt";
    case Joint::kThigh: return "thigh";
    case Joint::kGrf: return "grf";
  }
  return "?";
}
inline const char* to_string(Quantity q) {
  return q == Quantity::kAngle ? "angle" : q == Quantity::kVelocity ? "velocity" : "force";
}

/// Plausibility bounds every reader checks (a value outside is an error naming the file and the
/// place, not a number that overflows later in a derivative): |time| <= kMaxTrialTime s, and
/// |value| <= channel_abs_max() in SI.
inline constexpr double kMaxTrialTime = 1e7;
/// 2 pi rad (360 deg) for angles, 200 rad/s (about 11 500 deg/s) for velocities, 1e5 N for forces.
inline constexpr double channel_abs_max(Quantity q) {
  return q == Quantity::kAngle ? 6.283185307179586 : q == Quantity::kVelocity ? 200.0 : 1e5;
}

/// One mapped channel on the trial's time vector, SI units, tandem's sign convention.
struct Channel {
  Joint joint = Joint::kHip;
  Side side = Side::kNone;
  Quantity quantity = Quantity::kAngle;
  std::string source;        ///< the file's column / point name it came from
  Eigen::VectorXd values;    ///< same length as Trial::time
};

/// A gait event: the label is "Foot Strike" (heel strike) or "Foot Off" (toe off) for the events the
/// gait tools use; other labels from a C3D EVENT group are kept as they are.
struct Event {
  double time = 0;           ///< s, on the same clock as Trial::time
  Side side = Side::kNone;
  std::string label;
};
inline constexpr const char* kFootStrike = "Foot Strike";
inline constexpr const char* kFootOff = "Foot Off";

/// A raw analog channel (C3D ANALOG section) at its own rate, scaled to its unit.
struct AnalogChannel {
  std::string name;
  std::string unit;
  Eigen::VectorXd values;    ///< same length as Trial::analog_time
};

struct Trial {
  std::string source;                         ///< file the trial was read from
  Eigen::VectorXd time;                       ///< s, strictly increasing
  std::vector<Channel> channels;
  std::vector<Event> events;                  ///< sorted by time
  Eigen::VectorXd analog_time;                ///< s (empty without analog data)
  std::vector<AnalogChannel> analog;
  std::map<std::string, double> metadata;     ///< e.g. "leg_length_left_m", "PROCESSING:LLegLength"

  const Channel* find(Joint j, Side s, Quantity q = Quantity::kAngle) const {
    for (const auto& c : channels)
      if (c.joint == j && c.side == s && c.quantity == q) return &c;
    return nullptr;
  }
  bool has(Joint j, Side s, Quantity q = Quantity::kAngle) const { return find(j, s, q) != nullptr; }
  /// The channel, or a DataError naming the file and what is missing.
  const Channel& get(Joint j, Side s, Quantity q = Quantity::kAngle) const {
    if (const Channel* c = find(j, s, q)) return *c;
    throw DataError(source + ": no " + to_string(j) + " " + to_string(q) + " channel for side " + to_string(s));
  }
  double rate() const {
    return time.size() > 1 ? static_cast<double>(time.size() - 1) / (time(time.size() - 1) - time(0)) : 0.0;
  }
  /// Events with a label (and side, unless kNone is given), in time order.
  std::vector<Event> events_of(const std::string& label, Side s = Side::kNone) const {
    std::vector<Event> out;
    for (const auto& e : events)
      if (e.label == label && (s == Side::kNone || e.side == s)) out.push_back(e);
    return out;
  }
};

/// Sorts events by time, keeping the order of events with equal times (insertion sort: event lists
/// are short, and std::stable_sort's temporary buffer trips the test suite's allocation hook under ASan).
inline void sort_events(std::vector<Event>& ev) {
  for (std::size_t i = 1; i < ev.size(); ++i)
    for (std::size_t j = i; j > 0 && ev[j].time < ev[j - 1].time; --j) std::swap(ev[j], ev[j - 1]);
}

/// Renames event labels (e.g. a data set's "Foot Strike1" / "Foot Strike2" to kFootStrike): the
/// mapping is explicit, labels not in it are kept.
inline void rename_events(Trial& t, const std::map<std::string, std::string>& from_to) {
  for (auto& e : t.events)
    if (auto it = from_to.find(e.label); it != from_to.end()) e.label = it->second;
}

/// Data sets that number their events (Schreiber & Moissenet 2019: "Foot Strike1", "Foot Strike2")
/// get the canonical kFootStrike / kFootOff labels: only a label that is the canonical one followed by
/// digits is changed. Returns how many labels changed.
inline int canonical_event_labels(std::vector<Event>& ev) {
  int n = 0;
  for (auto& e : ev)
    for (const char* base : {kFootStrike, kFootOff}) {
      const std::string b = base;
      if (e.label.size() > b.size() && e.label.compare(0, b.size(), b) == 0 &&
          e.label.find_first_not_of("0123456789", b.size()) == std::string::npos) {
        e.label = b;
        ++n;
      }
    }
  return n;
}

/// Checks what every reader guarantees and throws a DataError naming `trial.source` otherwise: time
/// finite and strictly increasing (the sample index of a duplicated or backwards step is named), every
/// channel as long as the time vector and finite (the first non-finite sample is named), analog
/// channels as long as analog_time, events finite and sorted (src/io/trial.cpp).
void validate(const Trial& trial);

}  // namespace tandem::io
