#include "run_can.hpp"

#include <cstdio>

namespace tandem::app {

void add_can_options(CLI::App* sub, runtime::CanBackendConfig& cfg, const std::shared_ptr<CanRunOptions>& o) {
  sub->add_option("--iface", cfg.iface, "Can backend: SocketCAN interface (can0) or virtual (simulated AK motor)")
      ->capture_default_str();
  sub->add_option("--motor", cfg.motor, "Can backend: AK model (AK10-9, AK60-6, AK70-10, AK80-6, AK80-9, AK80-64)")
      ->capture_default_str();
  sub->add_option("--id", cfg.id, "Can backend: the motor's CAN id")->capture_default_str();
  sub->add_option("--motor-kp", cfg.motor_kp, "Can backend: impedance mode, joint stiffness of the motor's own PD, N m/rad")
      ->capture_default_str();
  sub->add_option("--motor-kd", cfg.motor_kd, "Can backend: impedance mode, joint damping of the motor's own PD, N m s/rad")
      ->capture_default_str();
  sub->add_option("--direction", cfg.direction, "Can backend: +1 or -1, motor rotation per knee flexion")
      ->capture_default_str();
  sub->add_option("--joint-offset", o->joint_offset_deg, "Can backend: knee angle (deg) at which the motor reads 0")
      ->capture_default_str();
  sub->add_flag("--set-zero", cfg.set_zero, "Can backend: set the motor's zero at start (knee at --joint-offset)");
  sub->add_option("--max-temperature", cfg.max_temperature_c, "Can backend: fault above this motor temperature, deg C")
      ->capture_default_str();
  sub->add_option("--max-missed-replies", cfg.max_missed_replies,
                  "Can backend: consecutive periods without the motor's reply tolerated before a fault")
      ->capture_default_str();
  sub->add_option("--inject", o->inject,
                  "Can backend, --iface virtual: KIND@SECONDS, KIND lost-reply, late-reply, bus-off, over-temperature, "
                  "motor-error (repeatable)");
}

void finish_can_options(runtime::CanBackendConfig& cfg, const CanRunOptions& o) {
  cfg.joint_offset = o.joint_offset_deg * 3.14159265358979323846 / 180.0;
  cfg.inject.clear();
  for (const std::string& s : o.inject) cfg.inject.push_back(runtime::parse_injection(s));
}

namespace {
std::string fault_list(std::uint32_t bits) {
  const std::string s = runtime::can_fault_names(bits);
  return s.empty() ? "none" : s;
}
}  // namespace

void print_can_summary(const runtime::RunConfig& cfg, const runtime::RunSummary& s) {
  const runtime::CanStats& c = s.can;
  const runtime::CanBackendConfig& cc = cfg.can;
  std::printf("can: %s, %s id %d, MIT mode", cc.iface.c_str(), cc.motor.c_str(), cc.id);
  if (cc.motor_kp > 0 || cc.motor_kd > 0)
    std::printf(" with the motor's PD (joint kp %.4g N m/rad, kd %.4g N m s/rad)", cc.motor_kp, cc.motor_kd);
  std::printf(": %llu commands, %llu replies, %llu missed, %llu late, bus %s, max temperature %d C\n",
              static_cast<unsigned long long>(c.commands), static_cast<unsigned long long>(c.replies),
              static_cast<unsigned long long>(c.missed), static_cast<unsigned long long>(c.late), runtime::to_string(c.bus),
              c.max_temperature_c);
  if (c.short_replies)
    std::printf("can: %llu replies had 6 bytes (no temperature, no error code): those watchdogs could not act on them\n",
                static_cast<unsigned long long>(c.short_replies));
  if (c.faults_seen)
    std::printf("can: device faults: %s (first at %.3f s, %llu faulty ticks): the supervisor latched its safe state\n",
                fault_list(c.faults_seen).c_str(), c.first_fault_t, static_cast<unsigned long long>(c.fault_ticks));
  else
    std::printf("can: device faults: none\n");
  std::printf("can: shutdown: zero torque and exit-motor-mode %s\n",
              !c.shutdown_sent ? "could NOT be sent: the motor may still be in motor mode"
                               : (c.shutdown_acknowledged ? "sent and answered" : "sent, not all answered"));
}

nlohmann::json can_json(const runtime::RunConfig& cfg, const runtime::RunSummary& s) {
  const runtime::CanStats& c = s.can;
  nlohmann::json faults = nlohmann::json::array();
  for (int b = 0; b < runtime::kCanFaultCount; ++b)
    if (c.faults_seen & (1u << b)) faults.push_back(runtime::can_fault_name(1u << b));
  return {{"iface", cfg.can.iface},
          {"motor", cfg.can.motor},
          {"id", cfg.can.id},
          {"motor_kp", cfg.can.motor_kp},
          {"motor_kd", cfg.can.motor_kd},
          {"commands", c.commands},
          {"replies", c.replies},
          {"missed", c.missed},
          {"late", c.late},
          {"foreign_frames", c.foreign},
          {"send_failed", c.send_failed},
          {"saturated_commands", c.saturated},
          {"short_replies", c.short_replies},
          {"bus_state", runtime::to_string(c.bus)},
          {"max_temperature_c", c.max_temperature_c},
          {"last_error_code", c.last_error},
          {"device_faults", faults},
          {"first_fault_t", c.first_fault_t},
          {"fault_ticks", c.fault_ticks},
          {"shutdown_sent", c.shutdown_sent},
          {"shutdown_acknowledged", c.shutdown_acknowledged}};
}

int can_exit_code(const runtime::RunSummary& s) { return s.can.faults_seen ? 5 : 0; }

}  // namespace tandem::app
