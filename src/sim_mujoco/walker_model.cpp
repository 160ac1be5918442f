// The MuJoCo model of the level-2 walker (MJCF generated from WalkerConfig) and one physics step.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "tandem/sim/walker.hpp"

namespace tandem::sim {

namespace {

void require(bool c, const std::string& msg) {
  if (!c) throw std::invalid_argument("walker config: " + msg);
}
bool pos_finite(double x) { return std::isfinite(x) && x > 0; }
bool nonneg_finite(double x) { return std::isfinite(x) && x >= 0; }

void check_segment(const Segment& s, const std::string& n) {
  require(pos_finite(s.length) && s.length < 2, n + ".length must be in (0, 2) m");
  require(pos_finite(s.mass), n + ".mass must be > 0");
  require(std::isfinite(s.com) && s.com >= 0 && s.com <= s.length, n + ".com must be in [0, length]");
  require(pos_finite(s.inertia), n + ".inertia must be > 0");
}
void check_gains(const ServoGains& g, const std::string& n) {
  require(nonneg_finite(g.kp) && nonneg_finite(g.kd), n + " gains must be finite and >= 0");
}

const char* kJointNames[kWalkerJoints] = {"root_x",         "root_z",          "root_pitch",
                                          "sound_hip",      "sound_knee",      "sound_ankle",
                                          "prosthetic_hip", "prosthetic_knee", "prosthetic_ankle"};
const char* kSideName[2] = {"sound", "prosthetic"};

// Locale-independent, round-trip formatting of a number for the MJCF text.
std::string num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

}  // namespace

void WalkerConfig::validate() const {
  const WalkerBody& b = body;
  require(pos_finite(b.pelvis_mass) && pos_finite(b.pelvis_inertia), "body.pelvis_mass/inertia must be > 0");
  require(std::isfinite(b.pelvis_com_height) && pos_finite(b.hip_width), "body.pelvis_com_height/hip_width");
  check_segment(b.thigh, "body.thigh");
  check_segment(b.sound_shank, "body.sound_shank");
  check_segment(b.prosthetic_shank, "body.prosthetic_shank");
  require(pos_finite(b.sound_foot_mass) && pos_finite(b.prosthetic_foot_mass) && pos_finite(b.foot_inertia),
          "body foot masses and inertia must be > 0");
  require(pos_finite(b.contact_radius) && pos_finite(b.ankle_height) && b.contact_radius <= b.ankle_height,
          "body.contact_radius must be in (0, ankle_height]");
  require(std::isfinite(b.heel_x) && std::isfinite(b.toe_x) && b.heel_x < b.toe_x, "body.heel_x < body.toe_x");
  require(pos_finite(b.friction), "body.friction must be > 0");
  require(std::isfinite(b.foot_com_x), "body.foot_com_x must be finite");
  check_gains(servos.hip, "servos.hip");
  check_gains(servos.knee, "servos.knee");
  check_gains(servos.ankle, "servos.ankle");
  check_gains(support.x, "support.x");
  check_gains(support.z, "support.z");
  check_gains(support.pitch, "support.pitch");
  require(std::isfinite(support.speed), "support.speed must be finite");
  const ActuatorParams& a = actuator;
  require(pos_finite(a.transmission_ratio), "actuator.transmission_ratio must be > 0");
  require(nonneg_finite(a.rotor_inertia) && nonneg_finite(a.viscous) && nonneg_finite(a.coulomb),
          "actuator.rotor_inertia/viscous/coulomb must be >= 0");
  require(pos_finite(a.torque_limit), "actuator.torque_limit must be > 0");
  require(std::isfinite(stops.min_angle) && std::isfinite(stops.max_angle) && stops.min_angle < stops.max_angle,
          "stops.min_angle < stops.max_angle");
  require(pos_finite(sensors.encoder_resolution) && nonneg_finite(sensors.imu_noise_sd) &&
              std::isfinite(sensors.imu_bias) && nonneg_finite(sensors.load_noise_sd) &&
              std::isfinite(sensors.load_offset),
          "sensors: resolution > 0, noise >= 0, bias/offset finite");
  require(pos_finite(timestep) && timestep <= 0.01, "timestep must be in (0, 0.01] s");
  require(control_every >= 1 && control_every <= 1000, "control_every must be in [1, 1000]");
  require(static_cast<int>(human.size()) <= kMaxHumanJoints, "human: at most kMaxHumanJoints channels");
  require(pos_finite(fixed_height), "fixed_height must be > 0");
  require(nonneg_finite(contact_threshold), "contact_threshold must be >= 0");
  require(nonneg_finite(duration), "duration must be >= 0");
}

std::string walker_mjcf(const WalkerConfig& cfg) {
  cfg.validate();
  const WalkerBody& b = cfg.body;
  const ActuatorParams& a = cfg.actuator;
  std::ostringstream x;
  const double r = b.contact_radius, foot_com_x = b.foot_com_x;
  x << "<mujoco model=\"tandem_walker\">\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
    << "  <option timestep=\"" << num(cfg.timestep) << "\" gravity=\"0 0 -9.81\" integrator=\"Euler\"/>\n"
    << "  <default><geom contype=\"0\" conaffinity=\"0\" rgba=\"0.7 0.7 0.7 1\"/></default>\n"
    << "  <worldbody>\n"
    << "    <light pos=\"0 -3 3\" dir=\"0 1 -1\"/>\n"
    << "    <geom name=\"floor\" type=\"plane\" size=\"100 2 0.1\" contype=\"1\" conaffinity=\"1\" friction=\""
    << num(b.friction) << " 0.005 0.0001\" rgba=\"0.8 0.85 0.8 1\"/>\n";
  const double h0 = cfg.fixed_pelvis ? cfg.fixed_height
                                     : b.thigh.length + b.sound_shank.length + b.ankle_height;
  x << "    <body name=\"pelvis\" pos=\"0 0 " << num(h0) << "\">\n";
  if (!cfg.fixed_pelvis) {
    x << "      <joint name=\"root_x\" type=\"slide\" axis=\"1 0 0\" limited=\"false\" damping=\""
      << num(cfg.support.x.kd) << "\"/>\n"
      << "      <joint name=\"root_z\" type=\"slide\" axis=\"0 0 1\" limited=\"false\" damping=\""
      << num(cfg.support.z.kd) << "\"/>\n"
      << "      <joint name=\"root_pitch\" type=\"hinge\" axis=\"0 -1 0\" limited=\"false\" damping=\""
      << num(cfg.support.pitch.kd) << "\"/>\n";
  }
  x << "      <inertial pos=\"0 0 " << num(b.pelvis_com_height) << "\" mass=\"" << num(b.pelvis_mass)
    << "\" diaginertia=\"" << num(b.pelvis_inertia) << " " << num(b.pelvis_inertia) << " " << num(b.pelvis_inertia)
    << "\"/>\n";
  // Visual capsules (no contact, no mass: inertias are explicit) only on request: they cost
  // collision broad-phase and kinematics time in every step.
  const bool vis = cfg.visual_geoms;
  if (vis)
    x << "      <geom type=\"capsule\" fromto=\"0 " << num(-b.hip_width / 2) << " 0 0 " << num(b.hip_width / 2)
      << " 0\" size=\"0.05\"/>\n"
      << "      <geom type=\"capsule\" fromto=\"0 0 0 0 0 " << num(2 * b.pelvis_com_height) << "\" size=\"0.08\"/>\n";
  for (int s = 0; s < 2; ++s) {
    const std::string n = kSideName[s];
    const Segment& sh = s == 0 ? b.sound_shank : b.prosthetic_shank;
    const double fm = s == 0 ? b.sound_foot_mass : b.prosthetic_foot_mass;
    const double y = (s == 0 ? 0.5 : -0.5) * b.hip_width;
    const ServoGains& hip = cfg.servos.hip;
    x << "      <body name=\"" << n << "_thigh\" pos=\"0 " << num(y) << " 0\">\n"
      << "        <joint name=\"" << n << "_hip\" type=\"hinge\" axis=\"0 -1 0\" limited=\"false\" damping=\""
      << num(hip.kd) << "\"/>\n"
      << "        <inertial pos=\"0 0 " << num(-b.thigh.com) << "\" mass=\"" << num(b.thigh.mass)
      << "\" diaginertia=\"" << num(b.thigh.inertia) << " " << num(b.thigh.inertia) << " " << num(b.thigh.inertia)
      << "\"/>\n";
    if (vis) x << "        <geom type=\"capsule\" fromto=\"0 0 0 0 0 " << num(-b.thigh.length) << "\" size=\"0.06\"/>\n";
    x << "        <body name=\"" << n << "_shank\" pos=\"0 0 " << num(-b.thigh.length) << "\">\n";
    if (s == 0) {
      x << "          <joint name=\"sound_knee\" type=\"hinge\" axis=\"0 1 0\" limited=\"false\" damping=\""
        << num(cfg.servos.knee.kd) << "\"/>\n";
    } else {
      // The prosthetic knee: the level-1 actuator (armature = reflected rotor inertia, viscous
      // damping, Coulomb friction as frictionloss) and the end stops as the joint range.
      const double Jr = a.rotor_inertia * a.transmission_ratio * a.transmission_ratio;
      x << "          <joint name=\"prosthetic_knee\" type=\"hinge\" axis=\"0 1 0\" limited=\"true\" range=\""
        << num(cfg.stops.min_angle) << " " << num(cfg.stops.max_angle) << "\" armature=\"" << num(Jr)
        << "\" damping=\"" << num(a.viscous) << "\" frictionloss=\"" << num(a.coulomb) << "\"/>\n";
    }
    x << "          <inertial pos=\"0 0 " << num(-sh.com) << "\" mass=\"" << num(sh.mass) << "\" diaginertia=\""
      << num(sh.inertia) << " " << num(sh.inertia) << " " << num(sh.inertia) << "\"/>\n";
    if (vis) x << "          <geom type=\"capsule\" fromto=\"0 0 0 0 0 " << num(-sh.length) << "\" size=\"0.045\"/>\n";
    x << "          <body name=\"" << n << "_foot\" pos=\"0 0 " << num(-sh.length) << "\">\n"
      << "            <joint name=\"" << n << "_ankle\" type=\"hinge\" axis=\"0 -1 0\" limited=\"false\" damping=\""
      << num(cfg.servos.ankle.kd) << "\"/>\n"
      << "            <inertial pos=\"" << num(foot_com_x) << " 0 " << num(-0.5 * b.ankle_height) << "\" mass=\""
      << num(fm) << "\" diaginertia=\"" << num(b.foot_inertia) << " " << num(b.foot_inertia) << " "
      << num(b.foot_inertia) << "\"/>\n";
    if (vis)
      x << "            <geom type=\"capsule\" fromto=\"" << num(b.heel_x) << " 0 " << num(r - b.ankle_height) << " "
        << num(b.toe_x) << " 0 " << num(r - b.ankle_height) << "\" size=\"" << num(0.9 * r) << "\"/>\n";
    for (const char* part : {"heel", "toe"}) {
      const double px = std::strcmp(part, "heel") == 0 ? b.heel_x : b.toe_x;
      x << "            <geom name=\"" << n << "_" << part << "\" type=\"sphere\" pos=\"" << num(px) << " 0 "
        << num(r - b.ankle_height) << "\" size=\"" << num(r) << "\" contype=\"2\" conaffinity=\"1\" condim=\"3\" friction=\""
        << num(b.friction) << " 0.005 0.0001\" rgba=\"0.3 0.3 0.8 1\"/>\n";
    }
    x << "          </body>\n        </body>\n      </body>\n";
  }
  x << "    </body>\n  </worldbody>\n  <actuator>\n";
  // Every servo and support is a plain motor: our code computes kp (q_ref - q) + kd dq_ref, the
  // -kd dq part is the joint damping above (implicit in MuJoCo's Euler integrator).
  const double cmax = a.torque_limit / a.transmission_ratio;
  for (int j = cfg.fixed_pelvis ? kSoundHip : kRootX; j < kWalkerJoints; ++j) {
    if (j == kProstheticKnee) {
      x << "    <motor name=\"knee_motor\" joint=\"prosthetic_knee\" gear=\"" << num(a.transmission_ratio)
        << "\" ctrllimited=\"true\" ctrlrange=\"" << num(-cmax) << " " << num(cmax) << "\"/>\n";
    } else {
      x << "    <motor name=\"" << kJointNames[j] << "_servo\" joint=\"" << kJointNames[j]
        << "\" gear=\"1\" ctrllimited=\"false\"/>\n";
    }
  }
  x << "  </actuator>\n</mujoco>\n";
  return x.str();
}

Walker::Walker(const WalkerConfig& cfg) : cfg_(cfg) {
  const std::string xml = walker_mjcf(cfg_);  // validates
  // Load from memory through a virtual file system (2.2.2 has no mj_loadXMLString).
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* fname = "tandem_walker.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), fname, static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("walker: cannot create the MuJoCo virtual file");
  const int idx = mj_findFileVFS(vfs.get(), fname);
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char err[1000] = "";
  m_ = mj_loadXML(fname, vfs.get(), err, sizeof err);
  mj_deleteVFS(vfs.get());
  if (!m_) throw std::runtime_error(std::string("walker: MuJoCo could not compile the model: ") + err);
  d_ = mj_makeData(m_);
  if (!d_) {
    mj_deleteModel(m_);
    throw std::runtime_error("walker: mj_makeData failed");
  }
  for (int j = 0; j < kWalkerJoints; ++j) {
    qadr_[j] = vadr_[j] = act_[j] = -1;
    const int id = mj_name2id(m_, mjOBJ_JOINT, kJointNames[j]);
    if (id < 0) continue;  // root joints with fixed_pelvis
    qadr_[j] = m_->jnt_qposadr[id];
    vadr_[j] = m_->jnt_dofadr[id];
    const std::string an = j == kProstheticKnee ? std::string("knee_motor") : std::string(kJointNames[j]) + "_servo";
    act_[j] = mj_name2id(m_, mjOBJ_ACTUATOR, an.c_str());
  }
  for (int s = 0; s < 2; ++s) {
    heel_geom_[s] = mj_name2id(m_, mjOBJ_GEOM, (std::string(kSideName[s]) + "_heel").c_str());
    toe_geom_[s] = mj_name2id(m_, mjOBJ_GEOM, (std::string(kSideName[s]) + "_toe").c_str());
    foot_geoms_[s] = {heel_geom_[s], toe_geom_[s]};
  }
  mj_forward(m_, d_);
}

Walker::~Walker() {
  if (d_) mj_deleteData(d_);
  if (m_) mj_deleteModel(m_);
}

void Walker::set_state(const double q[kWalkerJoints], const double dq[kWalkerJoints]) {
  for (int j = 0; j < kWalkerJoints; ++j)
    if (qadr_[j] >= 0 && (!std::isfinite(q[j]) || !std::isfinite(dq[j])))
      throw std::invalid_argument(std::string("walker: non-finite initial state of ") + kJointNames[j]);
  mj_resetData(m_, d_);
  for (int j = 0; j < kWalkerJoints; ++j) {
    if (qadr_[j] < 0) continue;
    // root_z is a slide relative to the body's default height
    d_->qpos[qadr_[j]] = j == kRootZ ? q[j] - m_->body_pos[3 * 1 + 2] : q[j];
    d_->qvel[vadr_[j]] = dq[j];
  }
  support_[0] = support_[1] = support_[2] = 0;
  knee_torque_ = 0;
  mj_forward(m_, d_);
}

double Walker::standing_height() const {
  double lowest = 1e300;
  for (int s = 0; s < 2; ++s)
    for (int g : foot_geoms_[s]) lowest = std::min(lowest, d_->geom_xpos[3 * g + 2] - m_->geom_size[3 * g]);
  const double hip_z = d_->xpos[3 * 1 + 2];  // pelvis body origin = hip axis
  return hip_z - lowest;
}

void Walker::step(const WalkerTargets& tg, double knee_torque) {
  for (int j = 0; j < kWalkerJoints; ++j) {
    if (act_[j] < 0) continue;
    if (j == kProstheticKnee) {
      const double tau = std::isfinite(knee_torque) ? knee_torque : 0.0;
      const double lim = cfg_.actuator.torque_limit;
      knee_torque_ = std::clamp(tau, -lim, lim);
      d_->ctrl[act_[j]] = knee_torque_ / cfg_.actuator.transmission_ratio;
      continue;
    }
    const ServoGains& g = j == kRootX       ? cfg_.support.x
                          : j == kRootZ     ? cfg_.support.z
                          : j == kRootPitch ? cfg_.support.pitch
                          : (j == kSoundHip || j == kProstheticHip) ? cfg_.servos.hip
                          : j == kSoundKnee ? cfg_.servos.knee
                                            : cfg_.servos.ankle;
    double q = d_->qpos[qadr_[j]];
    if (j == kRootZ) q += m_->body_pos[3 * 1 + 2];
    const double dq = d_->qvel[vadr_[j]];
    const double qref = std::isfinite(tg.q[j]) ? tg.q[j] : q;
    const double dref = std::isfinite(tg.dq[j]) ? tg.dq[j] : 0.0;
    const double u = g.kp * (qref - q) + g.kd * dref;
    d_->ctrl[act_[j]] = u;
    if (j <= kRootPitch) support_[j] = u - g.kd * dq;  // + the implicit damping -kd dq
  }
  mj_step(m_, d_);
}

WalkerState Walker::state() const {
  WalkerState s;
  s.t = d_->time;
  for (int j = 0; j < kWalkerJoints; ++j) {
    if (qadr_[j] < 0) continue;
    s.q[j] = d_->qpos[qadr_[j]] + (j == kRootZ ? m_->body_pos[3 * 1 + 2] : 0.0);
    s.dq[j] = d_->qvel[vadr_[j]];
  }
  if (cfg_.fixed_pelvis) s.q[kRootZ] = cfg_.fixed_height;
  for (int i = 0; i < d_->ncon; ++i) {
    const mjContact& c = d_->contact[i];
    for (int side = 0; side < 2; ++side) {
      bool mine = false;
      for (int g : foot_geoms_[side]) mine = mine || c.geom1 == g || c.geom2 == g;
      if (!mine) continue;
      mjtNum f[6];
      mj_contactForce(m_, d_, i, f);
      s.contact_force[side] += f[0];  // normal component (contact frame), compression positive
    }
  }
  for (int side = 0; side < 2; ++side) {
    const int tg = toe_geom_[side], hg = heel_geom_[side];
    s.toe_height[side] = d_->geom_xpos[3 * tg + 2] - m_->geom_size[3 * tg];
    s.heel_x[side] = d_->geom_xpos[3 * hg + 0];
    s.heel_height[side] = d_->geom_xpos[3 * hg + 2] - m_->geom_size[3 * hg];
  }
  s.support_fx = support_[0];
  s.support_fz = support_[1];
  s.support_my = support_[2];
  s.knee_torque = knee_torque_;
  return s;
}

int Walker::warnings() const {
  int n = 0;
  for (int i = 0; i < mjNWARNING; ++i) n += d_->warning[i].number;
  return n;
}

double Walker::total_mass() const { return mj_getTotalmass(m_); }

}  // namespace tandem::sim
