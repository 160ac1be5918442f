#include "tandem/runtime/tmotor.hpp"

#include <cctype>
#include <cmath>
#include <limits>

namespace tandem::runtime::tmotor {

namespace {

constexpr const char* kManualRanges =
    "CubeMars AK Series Actuator Driver Manual V1.0.8, p. 50 (MIT ranges: position +-12.5 rad, Kp 0-500, Kd 0-5)";

// MIT ranges of the manual's table, p. 50 (its last column is headed "AK80-80"; the manual is the
// AK80-64's and TMotorCANControl lists the same +-8 rad/s, +-144 N m as AK80-64).
constexpr AkModel kModels[] = {
    {"AK10-9", {-12.5, 12.5, -50.0, 50.0, -65.0, 65.0, 0.0, 500.0, 0.0, 5.0}, 9.0, 21,
     "manual p. 50; 21 pole pairs: Open Source Leg TMOTOR_MODELS"},
    {"AK60-6", {-12.5, 12.5, -45.0, 45.0, -15.0, 15.0, 0.0, 500.0, 0.0, 5.0}, 6.0, 0,
     "manual p. 50 (TMotorCANControl uses +-50 rad/s)"},
    {"AK70-10", {-12.5, 12.5, -50.0, 50.0, -25.0, 25.0, 0.0, 500.0, 0.0, 5.0}, 10.0, 0, "manual p. 50"},
    {"AK80-6", {-12.5, 12.5, -76.0, 76.0, -12.0, 12.0, 0.0, 500.0, 0.0, 5.0}, 6.0, 0, "manual p. 50"},
    {"AK80-9", {-12.5, 12.5, -50.0, 50.0, -18.0, 18.0, 0.0, 500.0, 0.0, 5.0}, 9.0, 21,
     "manual p. 50 and TMotorCANControl MIT_Params; 21 pole pairs: Open Source Leg TMOTOR_MODELS"},
    {"AK80-64", {-12.5, 12.5, -8.0, 8.0, -144.0, 144.0, 0.0, 500.0, 0.0, 5.0}, 64.0, 0,
     "manual p. 50 (column \"AK80-80\") and TMotorCANControl MIT_Params"},
};

bool iequal(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  return true;
}

void put_int32(std::uint8_t* b, std::int32_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  b[0] = static_cast<std::uint8_t>(u >> 24);
  b[1] = static_cast<std::uint8_t>(u >> 16);
  b[2] = static_cast<std::uint8_t>(u >> 8);
  b[3] = static_cast<std::uint8_t>(u);
}

// round toward zero of x clamped to [lo, hi] (int32 payloads: the manual's (int32_t) casts); NaN -> 0
std::int32_t to_int32(double x, double lo, double hi) {
  if (!std::isfinite(x)) {
    if (std::isnan(x)) return 0;
    x = x > 0 ? hi : lo;
  }
  x = x < lo ? lo : (x > hi ? hi : x);
  return static_cast<std::int32_t>(std::trunc(x));
}

CanFrame servo_frame(int motor_id, ServoPacket p, const std::uint8_t* data, std::uint8_t n) {
  CanFrame f;
  f.extended = true;
  f.id = (static_cast<std::uint32_t>(motor_id) & 0xFFu) | (static_cast<std::uint32_t>(p) << 8);
  f.dlc = n;
  for (std::uint8_t i = 0; i < n; ++i) f.data[i] = data[i];
  return f;
}

}  // namespace

std::span<const AkModel> models() { return {kModels, sizeof(kModels) / sizeof(kModels[0])}; }

const AkModel* find_model(std::string_view name) {
  for (const AkModel& m : kModels)
    if (iequal(m.name, name)) return &m;
  return nullptr;
}

std::string model_names() {
  std::string s;
  for (const AkModel& m : kModels) s += (s.empty() ? "" : ", ") + std::string(m.name);
  return s;
}

// ---- MIT mode ------------------------------------------------------------------------------------

std::uint32_t encode(double x, double min, double max, int bits) {
  const std::uint32_t top = (1u << bits) - 1u;
  if (!std::isfinite(x)) {
    if (std::isnan(x)) x = 0 < min ? min : (0 > max ? max : 0.0);
    else x = x > 0 ? max : min;
  }
  if (x <= min) return 0;
  if (x >= max) return top;
  const double span = max - min;
  const double u = std::floor((x - min) * (static_cast<double>(1u << bits) / span));
  return u >= static_cast<double>(top) ? top : static_cast<std::uint32_t>(u);
}

double decode(std::uint32_t u, double min, double max, int bits) {
  const std::uint32_t top = (1u << bits) - 1u;
  if (u > top) u = top;
  return min + static_cast<double>(u) * (max - min) / static_cast<double>(top);
}

void pack_command(const MitRanges& r, const MitCommand& c, std::uint8_t out[8]) {
  const std::uint32_t p = encode(c.p_des, r.p_min, r.p_max, kPositionBits);
  const std::uint32_t v = encode(c.v_des, r.v_min, r.v_max, kFieldBits);
  const std::uint32_t kp = encode(c.kp, r.kp_min, r.kp_max, kFieldBits);
  const std::uint32_t kd = encode(c.kd, r.kd_min, r.kd_max, kFieldBits);
  const std::uint32_t t = encode(c.t_ff, r.t_min, r.t_max, kFieldBits);
  out[0] = static_cast<std::uint8_t>(p >> 8);
  out[1] = static_cast<std::uint8_t>(p & 0xFFu);
  out[2] = static_cast<std::uint8_t>(v >> 4);
  out[3] = static_cast<std::uint8_t>(((v & 0xFu) << 4) | (kp >> 8));
  out[4] = static_cast<std::uint8_t>(kp & 0xFFu);
  out[5] = static_cast<std::uint8_t>(kd >> 4);
  out[6] = static_cast<std::uint8_t>(((kd & 0xFu) << 4) | (t >> 8));
  out[7] = static_cast<std::uint8_t>(t & 0xFFu);
}

CanFrame command_frame(const MitRanges& r, int motor_id, const MitCommand& c) {
  CanFrame f;
  f.id = static_cast<std::uint32_t>(motor_id) & 0x7FFu;
  f.dlc = 8;
  pack_command(r, c, f.data);
  return f;
}

bool is_special(const CanFrame& f, Special* s) {
  if (f.rtr || f.dlc != 8) return false;
  for (int i = 0; i < 7; ++i)
    if (f.data[i] != 0xFF) return false;
  if (f.data[7] < 0xFC || f.data[7] > 0xFE) return false;
  if (s) *s = static_cast<Special>(f.data[7]);
  return true;
}

bool unpack_command(const MitRanges& r, const CanFrame& f, MitCommand& c) {
  if (f.extended || f.rtr || f.dlc != 8 || is_special(f, nullptr)) return false;
  const std::uint8_t* d = f.data;
  const std::uint32_t p = (static_cast<std::uint32_t>(d[0]) << 8) | d[1];
  const std::uint32_t v = (static_cast<std::uint32_t>(d[2]) << 4) | (d[3] >> 4);
  const std::uint32_t kp = ((static_cast<std::uint32_t>(d[3]) & 0xFu) << 8) | d[4];
  const std::uint32_t kd = (static_cast<std::uint32_t>(d[5]) << 4) | (d[6] >> 4);
  const std::uint32_t t = ((static_cast<std::uint32_t>(d[6]) & 0xFu) << 8) | d[7];
  c.p_des = decode(p, r.p_min, r.p_max, kPositionBits);
  c.v_des = decode(v, r.v_min, r.v_max, kFieldBits);
  c.kp = decode(kp, r.kp_min, r.kp_max, kFieldBits);
  c.kd = decode(kd, r.kd_min, r.kd_max, kFieldBits);
  c.t_ff = decode(t, r.t_min, r.t_max, kFieldBits);
  return true;
}

CanFrame special_frame(int motor_id, Special s) {
  CanFrame f;
  f.id = static_cast<std::uint32_t>(motor_id) & 0x7FFu;
  f.dlc = 8;
  for (int i = 0; i < 7; ++i) f.data[i] = 0xFF;
  f.data[7] = static_cast<std::uint8_t>(s);
  return f;
}

bool unpack_reply(const MitRanges& r, const CanFrame& f, MitReply& out) {
  if (f.extended || f.rtr || (f.dlc != 6 && f.dlc != 8)) return false;
  const std::uint8_t* d = f.data;
  out.motor_id = d[0];
  out.p_code = static_cast<std::uint16_t>((static_cast<std::uint32_t>(d[1]) << 8) | d[2]);
  out.v_code = static_cast<std::uint16_t>((static_cast<std::uint32_t>(d[3]) << 4) | (d[4] >> 4));
  out.t_code = static_cast<std::uint16_t>(((static_cast<std::uint32_t>(d[4]) & 0xFu) << 8) | d[5]);
  out.position = decode(out.p_code, r.p_min, r.p_max, kPositionBits);
  out.velocity = decode(out.v_code, r.v_min, r.v_max, kFieldBits);
  out.torque = decode(out.t_code, r.t_min, r.t_max, kFieldBits);
  out.has_status = f.dlc == 8;
  out.temperature_raw = out.has_status ? d[6] : 0;
  out.error = out.has_status ? d[7] : 0;
  return true;
}

CanFrame reply_frame(const MitRanges& r, int can_id, int motor_id, double position, double velocity, double torque,
                     int temperature_raw, std::uint8_t error) {
  const std::uint32_t p = encode(position, r.p_min, r.p_max, kPositionBits);
  const std::uint32_t v = encode(velocity, r.v_min, r.v_max, kFieldBits);
  const std::uint32_t t = encode(torque, r.t_min, r.t_max, kFieldBits);
  CanFrame f;
  f.id = static_cast<std::uint32_t>(can_id) & 0x7FFu;
  f.dlc = 8;
  f.data[0] = static_cast<std::uint8_t>(motor_id);
  f.data[1] = static_cast<std::uint8_t>(p >> 8);
  f.data[2] = static_cast<std::uint8_t>(p & 0xFFu);
  f.data[3] = static_cast<std::uint8_t>(v >> 4);
  f.data[4] = static_cast<std::uint8_t>(((v & 0xFu) << 4) | (t >> 8));
  f.data[5] = static_cast<std::uint8_t>(t & 0xFFu);
  f.data[6] = static_cast<std::uint8_t>(temperature_raw < 0 ? 0 : (temperature_raw > 255 ? 255 : temperature_raw));
  f.data[7] = error;
  return f;
}

const char* error_name(std::uint8_t code) {
  switch (code) {
    case 0: return "no fault";
    case 1: return "over temperature";
    case 2: return "over current";
    case 3: return "over voltage";
    case 4: return "under voltage";
    case 5: return "encoder fault";
    case 6: return "phase current unbalance";
    default: return "unknown";
  }
}

// ---- servo mode ---------------------------------------------------------------------------------

CanFrame servo_set_current(int motor_id, double amps) {
  std::uint8_t b[4];
  put_int32(b, to_int32(amps * 1000.0, -60000.0, 60000.0));
  return servo_frame(motor_id, ServoPacket::kSetCurrent, b, 4);
}

CanFrame servo_set_current_brake(int motor_id, double amps) {
  std::uint8_t b[4];
  put_int32(b, to_int32(amps * 1000.0, 0.0, 60000.0));
  return servo_frame(motor_id, ServoPacket::kSetCurrentBrake, b, 4);
}

CanFrame servo_set_rpm(int motor_id, double erpm) {
  std::uint8_t b[4];
  put_int32(b, to_int32(erpm, -100000.0, 100000.0));
  return servo_frame(motor_id, ServoPacket::kSetRpm, b, 4);
}

CanFrame servo_set_position(int motor_id, double degrees, double counts_per_degree) {
  std::uint8_t b[4];
  constexpr double lo = static_cast<double>(std::numeric_limits<std::int32_t>::min());
  constexpr double hi = static_cast<double>(std::numeric_limits<std::int32_t>::max());
  put_int32(b, to_int32(degrees * counts_per_degree, lo, hi));
  return servo_frame(motor_id, ServoPacket::kSetPosition, b, 4);
}

CanFrame servo_set_origin(int motor_id, int mode) {
  const std::uint8_t b[1] = {static_cast<std::uint8_t>(mode < 0 ? 0 : (mode > 2 ? 2 : mode))};
  return servo_frame(motor_id, ServoPacket::kSetOrigin, b, 1);
}

namespace {
CanFrame servo_power(int motor_id, std::uint8_t last) {
  CanFrame f;
  f.extended = true;
  f.id = static_cast<std::uint32_t>(motor_id) & 0x1FFFFFFFu;
  f.dlc = 8;
  for (int i = 0; i < 7; ++i) f.data[i] = 0xFF;
  f.data[7] = last;
  return f;
}
}  // namespace

CanFrame servo_power_on(int motor_id) { return servo_power(motor_id, 0xFC); }
CanFrame servo_power_off(int motor_id) { return servo_power(motor_id, 0xFD); }

bool unpack_servo_status(const CanFrame& f, ServoStatus& out) {
  if (!f.extended || f.rtr || f.dlc != 8) return false;
  const std::uint8_t* d = f.data;
  auto i16 = [&](int k) {
    return static_cast<std::int16_t>(static_cast<std::uint16_t>((static_cast<std::uint32_t>(d[k]) << 8) | d[k + 1]));
  };
  out.motor_id = static_cast<int>(f.id & 0xFFu);
  out.position_deg = i16(0) * 0.1;
  out.velocity_erpm = i16(2) * 10.0;
  out.current_a = i16(4) * 0.01;
  out.temperature_c = static_cast<std::int8_t>(d[6]);
  out.error = d[7];
  return true;
}

double erpm_to_output_rad_s(const AkModel& m, double erpm) {
  if (m.pole_pairs <= 0) return std::numeric_limits<double>::quiet_NaN();
  return erpm * 2.0 * 3.14159265358979323846 / (60.0 * m.pole_pairs * m.gear_ratio);
}

}  // namespace tandem::runtime::tmotor
