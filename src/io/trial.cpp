#include "tandem/io/trial.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

namespace tandem::io {

namespace {
constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;
std::string num(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}
}  // namespace

void validate(const Trial& trial) {
  const std::string& f = trial.source;
  const Eigen::Index n = trial.time.size();
  if (n < 2) throw DataError(f + ": trial has " + std::to_string(n) + " samples (need at least 2)");
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(trial.time(i))) throw DataError(f + ": sample " + std::to_string(i) + ": time is not finite");
    if (!(std::fabs(trial.time(i)) <= kMaxTrialTime))
      throw DataError(f + ": sample " + std::to_string(i) + ": time " + num(trial.time(i)) + " s is outside [-" +
                      num(kMaxTrialTime) + ", " + num(kMaxTrialTime) + "] s");
    if (i > 0 && !(trial.time(i) > trial.time(i - 1)))
      throw DataError(f + ": sample " + std::to_string(i) + ": time " + num(trial.time(i)) +
                      (trial.time(i) == trial.time(i - 1) ? " duplicates the previous sample"
                                                          : " goes backwards from " + num(trial.time(i - 1))));
  }
  for (const auto& c : trial.channels) {
    const std::string what = std::string(to_string(c.joint)) + " " + to_string(c.quantity) + " " +
                             to_string(c.side) + " (\"" + c.source + "\")";
    if (c.values.size() != n)
      throw DataError(f + ": channel " + what + " has " + std::to_string(c.values.size()) + " samples, time has " +
                      std::to_string(n));
    const double lim = channel_abs_max(c.quantity);
    const char* si = c.quantity == Quantity::kAngle ? "rad" : c.quantity == Quantity::kVelocity ? "rad/s" : "N";
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!std::isfinite(c.values(i)))
        throw DataError(f + ": channel " + what + ": non-finite value at sample " + std::to_string(i) + " (t = " +
                        num(trial.time(i)) + " s)");
      if (!(std::fabs(c.values(i)) <= lim))
        throw DataError(f + ": channel " + what + ": " + num(c.values(i)) + " " + si + " at sample " + std::to_string(i) +
                        " (t = " + num(trial.time(i)) + " s) is outside the plausible range [-" + num(lim) + ", " +
                        num(lim) + "] " + si +
                        (c.quantity == Quantity::kAngle && std::fabs(c.values(i)) <= 360.0
                             ? " (it looks like degrees read as radians: check the column's unit)"
                             : ""));
    }
  }
  const Eigen::Index na = trial.analog_time.size();
  for (Eigen::Index i = 1; i < na; ++i)
    if (!(trial.analog_time(i) > trial.analog_time(i - 1)))
      throw DataError(f + ": analog sample " + std::to_string(i) + ": time not increasing");
  for (const auto& a : trial.analog)
    if (a.values.size() != na)
      throw DataError(f + ": analog channel \"" + a.name + "\" has " + std::to_string(a.values.size()) +
                      " samples, analog time has " + std::to_string(na));
  for (std::size_t k = 0; k < trial.events.size(); ++k) {
    if (!std::isfinite(trial.events[k].time))
      throw DataError(f + ": event " + std::to_string(k) + " (" + trial.events[k].label + "): time is not finite");
    if (k > 0 && trial.events[k].time < trial.events[k - 1].time)
      throw DataError(f + ": events not sorted by time at event " + std::to_string(k));
  }
}

std::vector<std::string> check_angle_units(const Trial& trial) {
  std::vector<std::string> warnings;
  for (const auto& c : trial.channels) {
    if (c.quantity != Quantity::kAngle || c.values.size() < 2) continue;
    if (c.joint != Joint::kKnee && c.joint != Joint::kHip && c.joint != Joint::kThigh) continue;
    const double lo = c.values.minCoeff(), hi = c.values.maxCoeff();
    const double maxabs = std::max(std::fabs(lo), std::fabs(hi)), rom = hi - lo;
    const std::string what = trial.source + ": " + to_string(c.side) + " " + to_string(c.joint) + " angle (\"" + c.source + "\")";
    // radians read as degrees: a walking knee or hip never stays within +-6.3 deg, but the numbers of an
    // angle in radians (|x| <= 2 pi) read as degrees do
    if (maxabs <= 2.0 * 3.14159265358979323846 / kDegPerRad + 1e-12 && rom * kDegPerRad >= 0.5) {
      const std::string msg = what + " stays within " + num(lo * kDegPerRad) + ".." + num(hi * kDegPerRad) +
                              " deg: it looks like an angle in radians read as degrees (check the column's unit: "
                              "\"rad\" in the column map, or the file's inDegrees header)";
      if (c.joint == Joint::kKnee) throw DataError(msg);
      warnings.push_back(msg);
    }
    // degrees read as radians: a range of motion over 180 deg
    if (rom > 3.14159265358979323846)
      throw DataError(what + " moves over " + num(rom * kDegPerRad) +
                      " deg: it looks like an angle in degrees read as radians (check the column's unit)");
  }
  return warnings;
}

std::optional<Side> parse_side(std::string_view s) {
  std::string low;
  for (char c : s) low += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (low == "left" || low == "l") return Side::kLeft;
  if (low == "right" || low == "r") return Side::kRight;
  return std::nullopt;
}

}  // namespace tandem::io
