// T-Motor / CubeMars AK series CAN codecs (docs/can.md): the MIT ("force control") mode used by
// `tandem run --backend can`, and the servo-mode commands the Open Source Leg library sends.
//
// Sources: CubeMars "AK Series Actuator Driver Manual" V1.0.8 (sec. 5.1-5.3, pp. 32-51: frame
// layouts, conversion routines, the per-model MIT ranges of p. 50) and the maintained Python drivers
// TMotorCANControl (neurobionics, mit_can.py / servo_can.py) and the Open Source Leg library
// (opensourceleg/actuators/tmotor.py). Where they differ, the choice is noted below.
//
// Every function is pure, allocation-free and defined for any input: non-finite values and values
// outside a field's range are saturated to a representable code (never a wrapped or undefined one).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "tandem/runtime/can_bus.hpp"

namespace tandem::runtime::tmotor {

/// The MIT-mode ranges of one model: each field of a command or reply is mapped linearly onto its
/// integer code over [min, max]. Module-output units: rad, rad/s, N m, N m/rad, N m s/rad.
struct MitRanges {
  double p_min, p_max;    ///< position
  double v_min, v_max;    ///< velocity
  double t_min, t_max;    ///< torque (feed-forward command, estimated torque in the reply)
  double kp_min, kp_max;  ///< position gain
  double kd_min, kd_max;  ///< velocity gain
};

/// One AK model: its MIT ranges, its internal reduction, and where the numbers come from.
struct AkModel {
  const char* name;       ///< "AK80-9"
  MitRanges mit;
  double gear_ratio;      ///< internal planetary reduction (the number after the dash)
  int pole_pairs;         ///< rotor pole pairs (servo-mode ERPM conversion); 0: no published value here
  const char* source;
};

/// The table (AK10-9, AK60-6, AK70-10, AK80-6, AK80-9, AK80-64).
std::span<const AkModel> models();
/// Case-insensitive lookup ("ak80-9" or "AK80-9"); nullptr when unknown.
const AkModel* find_model(std::string_view name);
/// "AK10-9, AK60-6, ..." for error messages.
std::string model_names();

// ---- MIT mode ------------------------------------------------------------------------------------

inline constexpr int kPositionBits = 16;
inline constexpr int kFieldBits = 12;  ///< velocity, kp, kd, torque

/// The manual's float_to_uint (p. 51): u = floor((x - min) 2^bits / (max - min)), with x clamped to
/// [min, max] and u to [0, 2^bits - 1] (the manual's formula gives 2^bits at x = max, which would
/// wrap to 0 in the frame; TMotorCANControl clamps x to max - 2 LSB instead). A non-finite x gives the
/// code of the in-range value nearest 0.
std::uint32_t encode(double x, double min, double max, int bits);
/// The manual's uint_to_float: min + u (max - min) / (2^bits - 1). decode(0) = min, decode(2^bits - 1)
/// = max; encode(decode(u)) == u for every code, and |decode(encode(x)) - x| < (max - min) / 2^bits
/// for x in [min, max].
double decode(std::uint32_t u, double min, double max, int bits);

struct MitCommand {
  double p_des = 0;  ///< rad
  double v_des = 0;  ///< rad/s
  double kp = 0;     ///< N m/rad
  double kd = 0;     ///< N m s/rad
  double t_ff = 0;   ///< N m
};

/// The 8 command bytes (manual p. 49): p 16 bits, v 12, kp 12, kd 12, t 12, big-endian bit fields:
///   [0] p[15:8]  [1] p[7:0]  [2] v[11:4]  [3] v[3:0] kp[11:8]  [4] kp[7:0]  [5] kd[11:4]
///   [6] kd[3:0] t[11:8]  [7] t[7:0]
/// (the manual's example code puts kp in byte 6; its table and TMotorCANControl put the torque there).
void pack_command(const MitRanges& r, const MitCommand& c, std::uint8_t out[8]);
/// Standard frame, identifier = the motor's CAN id, DLC 8.
CanFrame command_frame(const MitRanges& r, int motor_id, const MitCommand& c);
/// The motor side (the simulated motor): the decoded fields of a command frame. false: not an
/// 8-byte standard data frame, or a special frame.
bool unpack_command(const MitRanges& r, const CanFrame& f, MitCommand& c);

/// The special frames (manual p. 48): 7 bytes 0xFF and this last byte.
enum class Special : std::uint8_t {
  kEnterMotorMode = 0xFC,  ///< also "read the state" (the motor answers with a reply)
  kExitMotorMode = 0xFD,
  kSetZero = 0xFE,         ///< the current position becomes 0
};
CanFrame special_frame(int motor_id, Special s);
/// true when f is one of the special frames (its kind in *s).
bool is_special(const CanFrame& f, Special* s);

/// The motor's reply (manual p. 49): [0] motor id, [1..2] p 16 bits, [3] v[11:4], [4] v[3:0] t[11:8],
/// [5] t[7:0], and with DLC 8 also [6] temperature and [7] error code.
struct MitReply {
  int motor_id = 0;
  double position = 0;   ///< rad, within [p_min, p_max]: the motor's position wraps around there
  double velocity = 0;   ///< rad/s
  double torque = 0;     ///< N m (the manual's "torque"; TMotorCANControl treats it as i Kt)
  bool has_status = false;        ///< DLC 8: temperature and error code present
  int temperature_raw = 0;        ///< byte 6 as sent (deg C in TMotorCANControl; no offset applied here)
  std::uint8_t error = 0;         ///< byte 7, 0: no fault (error_name())
  std::uint16_t p_code = 0, v_code = 0, t_code = 0;  ///< the raw codes
};
/// false: not a reply (extended, RTR, or DLC other than 6 and 8). The identifier is not checked
/// here (see CanBackendConfig::reply_can_id).
bool unpack_reply(const MitRanges& r, const CanFrame& f, MitReply& out);
/// The motor side: a reply frame (standard, `can_id`, DLC 8) from codes of these values.
CanFrame reply_frame(const MitRanges& r, int can_id, int motor_id, double position, double velocity, double torque,
                     int temperature_raw, std::uint8_t error);

/// The MIT-mode error codes (TMotorCANControl MIT_Params; the manual's servo-mode list, p. 39, is
/// the same): 1 over temperature, 2 over current, 3 over voltage, 4 under voltage, 5 encoder,
/// 6 phase current unbalance. "unknown" otherwise.
const char* error_name(std::uint8_t code);

// ---- servo mode ---------------------------------------------------------------------------------
//
// Extended frames, identifier = controller id | (packet << 8) (manual p. 32), int32 payloads
// big-endian. Status frames (manual p. 39) come at a rate set in the motor (1-500 Hz).

enum class ServoPacket : std::uint8_t {
  kSetDuty = 0,
  kSetCurrent = 1,
  kSetCurrentBrake = 2,
  kSetRpm = 3,
  kSetPosition = 4,
  kSetOrigin = 5,
  kSetPositionSpeed = 6,
};

/// Current loop: int32 of amps x 1000, saturated to +-60 A (the manual's range, p. 34).
CanFrame servo_set_current(int motor_id, double amps);
/// Current brake: int32 of amps x 1000, saturated to 0..60 A.
CanFrame servo_set_current_brake(int motor_id, double amps);
/// Velocity loop: int32 of electrical rpm, saturated to +-100000 ERPM (p. 36).
CanFrame servo_set_rpm(int motor_id, double erpm);
/// Position loop: int32 of degrees x counts_per_degree, saturated to the int32 range. The default
/// 1 000 000 is TMotorCANControl's (comm_can_set_pos); the Open Source Leg library sends 10 counts per
/// degree and notes that the specification asks for 1 000 000 (its set_position).
CanFrame servo_set_position(int motor_id, double degrees, double counts_per_degree = 1e6);
/// Set origin: one byte, 0 temporary, 1 permanent, 2 restore the default (TMotorCANControl).
CanFrame servo_set_origin(int motor_id, int mode);
/// The frames the Open Source Leg and TMotorCANControl send to switch the motor on and off in servo
/// mode: the MIT special bytes in an extended frame with identifier = the motor id.
CanFrame servo_power_on(int motor_id);
CanFrame servo_power_off(int motor_id);

struct ServoStatus {
  int motor_id = 0;             ///< the identifier's low byte
  double position_deg = 0;      ///< int16 x 0.1 deg (-3200..3200 deg)
  double velocity_erpm = 0;     ///< int16 x 10 ERPM
  double current_a = 0;         ///< int16 x 0.01 A
  int temperature_c = 0;        ///< int8 (the manual: -20..127 deg C; the Open Source Leg reads it unsigned)
  std::uint8_t error = 0;       ///< as error_name()
};
/// false: not an 8-byte extended data frame.
bool unpack_servo_status(const CanFrame& f, ServoStatus& out);
/// rad/s of the output shaft from electrical rpm: erpm 2 pi / (60 pole_pairs gear_ratio). NaN when
/// the model has no pole-pair count here.
double erpm_to_output_rad_s(const AkModel& m, double erpm);

}  // namespace tandem::runtime::tmotor
