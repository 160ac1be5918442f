#include "tandem/sim/faults.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace tandem::sim {

namespace {
struct KindName {
  FaultKind k;
  const char* name;
};
constexpr KindName kKinds[] = {{FaultKind::kDropout, "dropout"},
                               {FaultKind::kMissing, "missing"},
                               {FaultKind::kNan, "nan"},
                               {FaultKind::kStuck, "stuck"},
                               {FaultKind::kBias, "bias"},
                               {FaultKind::kDelay, "delay"},
                               {FaultKind::kMissedHeelStrike, "missed_heel_strike"},
                               {FaultKind::kSaturation, "saturation"}};
struct ChannelName {
  FaultChannel c;
  const char* name;
};
constexpr ChannelName kChannels[] = {{FaultChannel::kKnee, "knee"},
                                     {FaultChannel::kThigh, "thigh"},
                                     {FaultChannel::kLoad, "load"},
                                     {FaultChannel::kHuman, "human"},
                                     {FaultChannel::kAll, "all"}};

[[noreturn]] void bad(const std::string& spec, const std::string& why) {
  throw std::invalid_argument("fault '" + spec + "': " + why +
                              " (expected KIND[:CHANNEL]@T0-T1[=VALUE], e.g. nan:thigh@5-5.5 or bias:knee@4-8=5)");
}

double number(const std::string& spec, const std::string& s, const char* what) {
  std::size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(s, &pos);
  } catch (const std::exception&) {
    bad(spec, std::string(what) + " '" + s + "' is not a number");
  }
  if (pos != s.size() || !std::isfinite(v)) bad(spec, std::string(what) + " '" + s + "' is not a finite number");
  return v;
}

constexpr double kDeg = 3.14159265358979323846 / 180.0;

bool is_angle(FaultChannel c) { return c == FaultChannel::kKnee || c == FaultChannel::kThigh || c == FaultChannel::kHuman; }
}  // namespace

const char* to_string(FaultKind k) {
  for (const auto& e : kKinds)
    if (e.k == k) return e.name;
  return "unknown";
}
const char* to_string(FaultChannel c) {
  for (const auto& e : kChannels)
    if (e.c == c) return e.name;
  return "unknown";
}

FaultSpec parse_fault(const std::string& spec) {
  FaultSpec f;
  f.text = spec;
  const auto at = spec.find('@');
  if (at == std::string::npos) bad(spec, "no '@' before the time window");
  std::string head = spec.substr(0, at), tail = spec.substr(at + 1);
  std::string kind = head, channel;
  if (const auto colon = head.find(':'); colon != std::string::npos) {
    kind = head.substr(0, colon);
    channel = head.substr(colon + 1);
  }
  bool found = false;
  for (const auto& e : kKinds)
    if (kind == e.name) {
      f.kind = e.k;
      found = true;
    }
  if (!found) {
    std::string list;
    for (const auto& e : kKinds) list += std::string(list.empty() ? "" : ", ") + e.name;
    bad(spec, "unknown kind '" + kind + "' (one of: " + list + ")");
  }
  // default channels
  switch (f.kind) {
    case FaultKind::kMissedHeelStrike:
    case FaultKind::kSaturation:
      f.channel = FaultChannel::kLoad;
      break;
    case FaultKind::kMissing:
      f.channel = FaultChannel::kAll;
      break;
    default:
      if (channel.empty()) bad(spec, std::string("kind '") + to_string(f.kind) + "' needs a channel (knee, thigh, load, human, all)");
  }
  if (!channel.empty()) {
    found = false;
    for (const auto& e : kChannels)
      if (channel == e.name) {
        f.channel = e.c;
        found = true;
      }
    if (!found) bad(spec, "unknown channel '" + channel + "' (one of: knee, thigh, load, human, all)");
    if ((f.kind == FaultKind::kMissedHeelStrike || f.kind == FaultKind::kSaturation) && f.channel != FaultChannel::kLoad)
      bad(spec, "this kind applies to the load channel only");
    if (f.kind == FaultKind::kMissing && f.channel != FaultChannel::kAll)
      bad(spec, "missing samples affect every channel (channel: all)");
  }
  std::string window = tail, value;
  if (const auto eq = tail.find('='); eq != std::string::npos) {
    window = tail.substr(0, eq);
    value = tail.substr(eq + 1);
  }
  const auto dash = window.find('-', 1);
  if (dash == std::string::npos) bad(spec, "time window '" + window + "' is not T0-T1");
  f.t0 = number(spec, window.substr(0, dash), "T0");
  f.t1 = number(spec, window.substr(dash + 1), "T1");
  if (!(f.t0 >= 0 && f.t1 > f.t0)) bad(spec, "expected 0 <= T0 < T1");
  if (!(f.t1 <= 1e6)) bad(spec, "T1 must be at most 1e6 s");
  if (!value.empty()) {
    const double v = number(spec, value, "VALUE");
    f.has_value = true;
    switch (f.kind) {
      case FaultKind::kStuck:
      case FaultKind::kBias:
        // plausible sensor values: an angle within +-360 deg, a load within +-1e5 N
        if (is_angle(f.channel) && !(std::fabs(v) <= 360)) bad(spec, "an angle value must be in [-360, 360] deg");
        if (!is_angle(f.channel) && !(std::fabs(v) <= 1e5)) bad(spec, "a load value must be in [-1e5, 1e5] N");
        f.value = (is_angle(f.channel) ? kDeg : 1.0) * v;
        if (f.channel == FaultChannel::kAll) bad(spec, "a value needs one channel (its unit depends on it)");
        break;
      case FaultKind::kDelay:
        if (!(v > 0 && v <= 1.0)) bad(spec, "delay must be in (0, 1] s");
        f.value = v;
        break;
      case FaultKind::kSaturation:
        if (!(v > 0 && v <= 1e5)) bad(spec, "saturation level must be in (0, 1e5] N");
        f.value = v;
        break;
      default:
        bad(spec, std::string("kind '") + to_string(f.kind) + "' takes no value");
    }
  } else {
    if (f.kind == FaultKind::kBias) bad(spec, "bias needs a value (=deg or =N)");
    if (f.kind == FaultKind::kDelay) bad(spec, "delay needs a value (=s)");
    if (f.kind == FaultKind::kSaturation) f.value = 400;
  }
  return f;
}

FaultInjector::FaultInjector(std::vector<FaultSpec> faults, double control_dt, double transmission_ratio)
    : faults_(std::move(faults)), slots_(faults_.size()), dt_(control_dt), ratio_(transmission_ratio) {
  if (faults_.size() > 32) throw std::invalid_argument("at most 32 faults per run");
  double max_delay = 0;
  for (const FaultSpec& f : faults_)
    if (f.kind == FaultKind::kDelay) max_delay = std::max(max_delay, f.value);
  history_.resize(static_cast<std::size_t>(std::ceil(max_delay / control_dt)) + 2);
}

std::uint32_t FaultInjector::active_mask(double t) const {
  std::uint32_t m = 0;
  for (std::size_t i = 0; i < faults_.size(); ++i)
    if (faults_[i].active(t)) m |= 1u << i;
  return m;
}

namespace {
template <typename F>
void for_channel(FaultChannel c, Sample<double>& s, const Sample<double>& src, F&& f) {
  const bool all = c == FaultChannel::kAll;
  if (all || c == FaultChannel::kKnee) {
    f(s.motor_angle, src.motor_angle);
    f(s.motor_velocity, src.motor_velocity);
  }
  if (all || c == FaultChannel::kThigh) f(s.thigh_angle, src.thigh_angle);
  if (all || c == FaultChannel::kLoad) f(s.load_fz, src.load_fz);
  if (all || c == FaultChannel::kHuman)
    for (int j = 0; j < kMaxHumanJoints; ++j) {
      f(s.human_angle[j], src.human_angle[j]);
      f(s.human_velocity[j], src.human_velocity[j]);
    }
}
}  // namespace

void FaultInjector::apply_one(const FaultSpec& f, Slot& sl, Sample<double>& in, const Sample<double>& clean,
                              double load_signal) {
  switch (f.kind) {
    case FaultKind::kDropout:
      for_channel(f.channel, in, sl.held, [](double& x, double h) { x = h; });
      break;
    case FaultKind::kStuck:
      if (f.has_value) {
        const double v = f.value;
        if (f.channel == FaultChannel::kKnee) {
          // the value is a joint angle: the encoder reads it through the transmission; velocity 0
          in.motor_angle = v * ratio_;
          in.motor_velocity = 0;
        } else {
          for_channel(f.channel, in, sl.held, [v](double& x, double) { x = v; });
        }
      } else {
        for_channel(f.channel, in, sl.held, [](double& x, double h) { x = h; });
      }
      break;
    case FaultKind::kNan:
      for_channel(f.channel, in, clean, [](double& x, double) { x = std::numeric_limits<double>::quiet_NaN(); });
      break;
    case FaultKind::kBias: {
      const double v = f.value;
      if (f.channel == FaultChannel::kKnee) {
        in.motor_angle += v * ratio_;
      } else {
        for_channel(f.channel, in, clean, [v](double& x, double) { x += v; });
      }
      break;
    }
    case FaultKind::kDelay: {
      const auto lag = static_cast<std::size_t>(std::llround(f.value / dt_));
      const std::size_t n = history_.size();
      const std::size_t back = std::min(lag, filled_ > 0 ? filled_ - 1 : 0);
      const Sample<double>& old = history_[(head_ + n - 1 - back) % n];
      for_channel(f.channel, in, old, [](double& x, double h) { x = h; });
      break;
    }
    case FaultKind::kMissedHeelStrike:
      in.load_fz -= load_signal;
      break;
    case FaultKind::kSaturation:
      if (in.load_fz > f.value) in.load_fz = f.value;
      break;
    case FaultKind::kMissing:
      break;
  }
}

bool FaultInjector::apply(Sample<double>& in, double load_signal) {
  const Sample<double> clean = in;
  history_[head_] = clean;
  head_ = (head_ + 1) % history_.size();
  filled_ = std::min(filled_ + 1, history_.size());
  bool present = true;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const FaultSpec& f = faults_[i];
    Slot& sl = slots_[i];
    const bool on = f.active(in.t);
    if (on && !sl.was_active) sl.held = clean;
    sl.was_active = on;
    if (!on) continue;
    if (f.kind == FaultKind::kMissing) present = false;
    apply_one(f, sl, in, clean, load_signal);
  }
  return present;
}

}  // namespace tandem::sim
