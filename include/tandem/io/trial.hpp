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
#include "tandem/io/side.hpp"

namespace tandem::io {

/// kGrf: a vertical ground reaction force (quantity kForce); kThigh: thigh inclination to the vertical.
enum class Joint { kHip, kKnee, kAnkle, kPelvisTilt, kThigh, kGrf };
enum class Quantity { kAngle, kVelocity, kForce };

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

/// The event labels that mean a heel strike (kFootStrike) or a toe off (kFootOff). Labels match
/// ignoring case, '_' / '-' / repeated spaces and trailing digits ("Foot Strike2" is "foot strike"),
/// and a side prefix "L", "R", "Left", "Right" (with or without a space, '_' or '-': "LHS", "Right
/// Foot Off", "R_TO") gives the side of an event that has none (a prefix that contradicts the event's
/// side leaves the label unknown).
struct EventVocabulary {
  std::vector<std::string> foot_strike, foot_off;
  std::string origin = "built-in";
  /// The common labels: Vicon/C3D "Foot Strike" / "Foot Off", "FS"/"FO", manual and automatic marks
  /// "mFS"/"mFO", "eFS"/"eFO", "HS"/"TO", "Heel Strike"/"Toe Off", "IC"/"Initial Contact",
  /// "Heel Contact"/"HC", "Foot Contact", "Touch Down"/"TD", "Lift Off"/"LO", "Foot Lift".
  static EventVocabulary builtin() {
    EventVocabulary v;
    v.foot_strike = {"foot strike", "fs",  "mfs", "efs",          "hs",         "heel strike", "heelstrike",
                     "ic",          "initial contact", "heel contact", "hc", "foot contact", "touch down",
                     "touchdown",   "td"};
    v.foot_off = {"foot off", "fo", "mfo", "efo", "to", "toe off", "toeoff", "lift off", "liftoff", "lo", "foot lift"};
    return v;
  }
  /// The normal form labels are compared in: lower case, '_' and '-' as spaces, single spaces, no
  /// trailing digits or spaces.
  static std::string normal(const std::string& label) {
    std::string s;
    for (char c : label) {
      char d = (c == '_' || c == '-') ? ' ' : static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
      if (d == ' ' && (s.empty() || s.back() == ' ')) continue;
      s += d;
    }
    while (!s.empty() && (s.back() == ' ' || (s.back() >= '0' && s.back() <= '9'))) s.pop_back();
    return s;
  }
  /// kFootStrike, kFootOff or "" for a normalised label without side prefix.
  const char* kind_of(const std::string& normal_label) const {
    for (const auto& l : foot_strike)
      if (normal(l) == normal_label) return kFootStrike;
    for (const auto& l : foot_off)
      if (normal(l) == normal_label) return kFootOff;
    return "";
  }
};

/// What apply_event_vocabulary() did.
struct EventLabelReport {
  int renamed = 0;                    ///< labels changed to kFootStrike / kFootOff
  int side_from_label = 0;            ///< events whose side came from the label's prefix
  std::map<std::string, int> unknown; ///< labels not in the vocabulary (kept as they are), with counts
  int dropped_no_side = 0;            ///< strikes / offs without any side (the gait tools cannot use them)
  /// "3 events with labels not in the vocabulary: 'Event' x2, 'X' x1" ("" when all were known).
  std::string unknown_text() const {
    if (unknown.empty()) return "";
    int n = 0;
    std::string s;
    for (const auto& [l, c] : unknown) {
      n += c;
      s += (s.empty() ? "'" : ", '") + l + "' x" + std::to_string(c);
    }
    return std::to_string(n) + " event(s) with labels not in the event vocabulary: " + s;
  }
};

/// Renames the labels of `ev` that the vocabulary knows to kFootStrike / kFootOff (and takes a side
/// from a side prefix where the event has none); other labels are kept and counted.
inline EventLabelReport apply_event_vocabulary(std::vector<Event>& ev, const EventVocabulary& v) {
  EventLabelReport r;
  for (auto& e : ev) {
    const std::string n = EventVocabulary::normal(e.label);
    const char* kind = v.kind_of(n);
    Side prefix_side = Side::kNone;
    if (!*kind) {  // a side prefix: "left ", "right ", "l", "r" (LHS, RTO, "Left Foot Strike")
      for (const auto& [pre, side] : {std::pair<const char*, Side>{"left ", Side::kLeft}, {"right ", Side::kRight},
                                      {"left", Side::kLeft}, {"right", Side::kRight}, {"l ", Side::kLeft},
                                      {"r ", Side::kRight}, {"l", Side::kLeft}, {"r", Side::kRight}}) {
        const std::string p = pre;
        if (n.size() > p.size() && n.compare(0, p.size(), p) == 0) {
          const char* k = v.kind_of(n.substr(p.size()));
          if (*k) {
            kind = k;
            prefix_side = side;
            break;
          }
        }
      }
    }
    if (!*kind || (prefix_side != Side::kNone && e.side != Side::kNone && e.side != prefix_side)) {
      if (e.label != kFootStrike && e.label != kFootOff) ++r.unknown[e.label];
      continue;
    }
    if (prefix_side != Side::kNone && e.side == Side::kNone) {
      e.side = prefix_side;
      ++r.side_from_label;
    }
    if (e.label != kind) {
      e.label = kind;
      ++r.renamed;
    }
    if (e.side == Side::kNone) ++r.dropped_no_side;
  }
  return r;
}

/// The built-in vocabulary applied (data sets that number their events, "Foot Strike1"; other labs'
/// "mFS" / "eFO", "LHS", ...). Returns how many labels changed.
inline int canonical_event_labels(std::vector<Event>& ev) {
  return apply_event_vocabulary(ev, EventVocabulary::builtin()).renamed;
}

/// Checks what every reader guarantees and throws a DataError naming `trial.source` otherwise: time
/// finite and strictly increasing (the sample index of a duplicated or backwards step is named), every
/// channel as long as the time vector and finite (the first non-finite sample is named), analog
/// channels as long as analog_time, events finite and sorted (src/io/trial.cpp).
void validate(const Trial& trial);

/// Unit plausibility of the hip, knee and thigh angles of a gait trial (after validate()): a knee
/// that stays within +-6.3 deg while it moves (>= 0.5 deg) is an angle in radians read as degrees, a
/// DataError saying so and naming the channel; a hip or thigh doing the same gives a warning (a
/// standing trial may); any of them moving over 180 deg is an angle in degrees read as radians
/// (DataError). Returns the warnings.
std::vector<std::string> check_angle_units(const Trial& trial);

}  // namespace tandem::io
