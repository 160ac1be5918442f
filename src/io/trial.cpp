#include "tandem/io/trial.hpp"

#include <cmath>
#include <sstream>

namespace tandem::io {

namespace {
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
                        num(lim) + "] " + si);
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

}  // namespace tandem::io
