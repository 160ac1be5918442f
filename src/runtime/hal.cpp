#include "tandem/runtime/hal.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "tandem/eval/metrics.hpp"
#include "tandem/fit/signal.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/csv_reader.hpp"
#include "tandem/io/table.hpp"
#include "tandem/sim/scenarios.hpp"

namespace tandem::runtime {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = 3.14159265358979323846 / 180.0;
}  // namespace

Sample<double> Backend::read_sample(double t, std::uint32_t seq) {
  Sample<double> s;
  s.t = t;
  s.seq = seq;
  double a = 0, v = 0;
  if (encoder().read(a, v)) {
    s.motor_angle = a;
    s.motor_velocity = v;
  } else {
    s.motor_angle = s.motor_velocity = kNaN;
  }
  double phi = 0;
  s.thigh_angle = imu().read(phi) ? phi : kNaN;
  double fz = 0;
  s.load_fz = load_cell().read(fz) ? fz : kNaN;
  double ha[kMaxHumanJoints] = {}, hv[kMaxHumanJoints] = {};
  const int n = human().read(ha, hv);
  for (int j = 0; j < kMaxHumanJoints; ++j) {
    s.human_angle[j] = n < 0 ? kNaN : ha[j];
    s.human_velocity[j] = n < 0 ? kNaN : hv[j];
  }
  s.estop = estop();
  return s;
}

// ---- simulator ---------------------------------------------------------------------------------

SimBackend::SimBackend(const SimBackendConfig& cfg) : cfg_(cfg), sensors_(cfg.sensors) {
  if (!(std::isfinite(cfg.control_dt) && cfg.control_dt > 0) || cfg.substeps < 1)
    throw std::invalid_argument("sim backend: control_dt must be > 0 and substeps >= 1");
  if (cfg.prosthetic_side == io::Side::kNone)
    throw std::invalid_argument("sim backend: prosthetic_side must be left or right");
  const io::Table tb = io::read_table(cfg.trial_csv);
  const std::string pro = cfg.prosthetic_side == io::Side::kLeft ? "l" : "r", snd = pro == "l" ? "r" : "l";
  t_ = tb.column("time_s");
  if (t_.size() < 3) throw io::DataError(cfg.trial_csv + ": fewer than 3 samples");
  phi_ = tb.column("hip_flexion_" + pro + "_deg") * kDeg;
  const Eigen::VectorXd hip = tb.column("hip_flexion_" + snd + "_deg") * kDeg;
  const Eigen::VectorXd knee = tb.column("knee_flexion_" + snd + "_deg") * kDeg;
  if (!(t_.allFinite() && phi_.allFinite() && hip.allFinite() && knee.allFinite()))
    throw io::DataError(cfg.trial_csv + ": non-finite value in the trial");
  dphi_ = fit::derivative(t_, phi_);  // throws on non-increasing time
  ddphi_ = fit::derivative(t_, dphi_);
  h_angle_ = {hip, knee};
  h_vel_ = {fit::derivative(t_, hip), fit::derivative(t_, knee)};
  knee_ = tb.column("knee_flexion_" + pro + "_deg") * kDeg;
  if (!knee_.allFinite()) throw io::DataError(cfg.trial_csv + ": non-finite value in the trial");
  x_.theta = knee_(0);
  x_.t = 0;
  // The stance load from the trial's events, the same model as `tandem sim` (scenario_recorded).
  events_ = cfg.events_csv;
  if (events_.empty()) {
    const std::filesystem::path p(cfg.trial_csv);
    const std::string stem = p.stem().string();
    if (stem.size() > 7 && stem.compare(stem.size() - 7, 7, "_angles") == 0) {
      const std::filesystem::path e = p.parent_path() / (stem.substr(0, stem.size() - 7) + "_events.csv");
      if (std::filesystem::exists(e)) events_ = e.string();
    }
  }
  const char pro_side = pro == "l" ? 'L' : 'R';
  if (!events_.empty()) {
    grf_ = sim::stance_load_from_events(t_, io::read_events_csv(events_), pro_side, cfg.body_mass);
    if (!(grf_.maxCoeff() > 0))
      warnings_.push_back(events_ + ": no heel strike or toe off of the prosthetic side: the load cell reads 0 N "
                                    "(MLCM and FSM will report missing heel strikes)");
  } else {
    grf_ = Eigen::VectorXd::Zero(t_.size());
    warnings_.push_back(cfg.trial_csv + ": no events file (<stem>_events.csv) beside the trial: the load cell reads "
                                        "0 N (MLCM and FSM will report missing heel strikes)");
  }
  enc_.b = this;
  imu_.b = this;
  load_.b = this;
  human_.b = this;
}

double SimBackend::wrap(double t) const {
  const double T = trial_duration();
  return t_(0) + std::fmod(t, T);
}

sim::ThighMotion SimBackend::motion(double t) const {
  const double q = wrap(t);
  sim::ThighMotion m;
  m.phi = eval::interpolate(t_, phi_, q);
  m.dphi = eval::interpolate(t_, dphi_, q);
  m.ddphi = eval::interpolate(t_, ddphi_, q);
  // the stance load as a prescribed moment at the recorded knee (as sim::run_closed_loop by default)
  if (cfg_.stance_moment)
    m.knee_moment = sim::knee_load_moment(eval::interpolate(t_, grf_, q), eval::interpolate(t_, knee_, q),
                                          cfg_.shank.thigh_length, cfg_.shank.length);
  return m;
}

bool SimBackend::begin_tick(double t) {
  // zero-order hold of the last torque over the interval; whole control periods of plant steps
  const double h = cfg_.control_dt / cfg_.substeps;
  const auto periods = static_cast<long>(std::llround((t - t_now_) / cfg_.control_dt));
  for (long p = 0; p < periods; ++p) {
    const sim::ThighMotion m = motion(t_now_ + static_cast<double>(p) * cfg_.control_dt);
    for (int s = 0; s < cfg_.substeps; ++s) sim::rk4_step(cfg_.shank, cfg_.actuator, cfg_.stops, m, act_.torque, h, x_);
  }
  t_now_ = t;
  return true;
}

bool SimBackend::Enc::read(double& a, double& v) {
  const double r = b->cfg_.actuator.transmission_ratio;
  a = b->sensors_.encoder_motor_angle(b->x_.theta, r);
  v = b->x_.dtheta * r;
  return std::isfinite(a) && std::isfinite(v);
}
bool SimBackend::ImuS::read(double& phi) {
  phi = b->sensors_.imu_thigh_angle(b->motion(b->t_now_).phi);
  return true;
}
bool SimBackend::Load::read(double& fz) {
  fz = b->sensors_.load_cell(eval::interpolate(b->t_, b->grf_, b->wrap(b->t_now_)));
  return true;
}
int SimBackend::Human::read(double* angle, double* velocity) {
  const double q = b->wrap(b->t_now_);
  const int n = static_cast<int>(b->h_angle_.size());
  for (int j = 0; j < n; ++j) {
    angle[j] = eval::interpolate(b->t_, b->h_angle_[static_cast<std::size_t>(j)], q);
    velocity[j] = eval::interpolate(b->t_, b->h_vel_[static_cast<std::size_t>(j)], q);
  }
  return n;
}

// ---- replay ------------------------------------------------------------------------------------

ReplayBackend::ReplayBackend(const std::string& log_path) : log_(read_log(log_path)) { wire(); }
ReplayBackend::ReplayBackend(Log log) : log_(std::move(log)) { wire(); }

void ReplayBackend::wire() {
  for (const LogRecord& r : log_.records)
    if (r.kind == static_cast<std::uint32_t>(RecordKind::kTick)) ticks_.push_back(&r);
  act_.b = this;
  enc_.b = this;
  imu_.b = this;
  load_.b = this;
  human_.b = this;
}

bool ReplayBackend::begin_tick(double) {
  if (next_ >= ticks_.size()) return false;
  cur_ = ticks_[next_++];
  return true;
}

Sample<double> ReplayBackend::read_sample(double, std::uint32_t) {
  return cur_ ? sample_of(*cur_) : Sample<double>{};
}

void ReplayBackend::Act::command(double tau) {
  if (!b->cur_) return;
  const double logged = b->cur_->torque;
  if (std::memcmp(&tau, &logged, sizeof(double)) != 0) {
    if (b->first_mismatch_ < 0) b->first_mismatch_ = static_cast<std::int64_t>(b->next_ - 1);
    ++b->mismatches_;
  }
}
bool ReplayBackend::Enc::read(double& a, double& v) {
  if (!b->cur_) return false;
  a = b->cur_->motor_angle;
  v = b->cur_->motor_velocity;
  return true;
}
bool ReplayBackend::ImuS::read(double& phi) {
  if (!b->cur_) return false;
  phi = b->cur_->thigh_angle;
  return true;
}
bool ReplayBackend::Load::read(double& fz) {
  if (!b->cur_) return false;
  fz = b->cur_->load_fz;
  return true;
}
int ReplayBackend::Human::read(double* angle, double* velocity) {
  if (!b->cur_) return -1;
  for (int j = 0; j < kMaxHumanJoints; ++j) {
    angle[j] = b->cur_->human_angle[j];
    velocity[j] = b->cur_->human_velocity[j];
  }
  return kMaxHumanJoints;
}

}  // namespace tandem::runtime
