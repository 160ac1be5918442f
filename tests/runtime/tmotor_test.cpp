// The T-Motor AK codecs (tmotor.hpp) against the published frame layouts and conversion routines:
// CubeMars "AK Series Actuator Driver Manual" V1.0.8 (pp. 32-51) and the maintained Python drivers
// TMotorCANControl (mit_can.py, servo_can.py) and the Open Source Leg library (actuators/tmotor.py).
#include "tandem/runtime/tmotor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace tandem::runtime::tmotor {
namespace {

std::vector<int> bytes(const CanFrame& f) { return std::vector<int>(f.data, f.data + f.dlc); }

const MitRanges& ak80_9() { return find_model("AK80-9")->mit; }

TEST(TmotorModels, TableHoldsTheManualsRanges) {
  // manual V1.0.8 p. 50 (speed, torque per model; position +-12.5 rad, Kp 0-500, Kd 0-5 for all)
  struct Row {
    const char* name;
    double v, t;
  } rows[] = {{"AK10-9", 50, 65}, {"AK60-6", 45, 15}, {"AK70-10", 50, 25},
              {"AK80-6", 76, 12}, {"AK80-9", 50, 18}, {"AK80-64", 8, 144}};
  ASSERT_EQ(models().size(), 6u);
  for (const Row& r : rows) {
    const AkModel* m = find_model(r.name);
    ASSERT_NE(m, nullptr) << r.name;
    EXPECT_EQ(m->mit.p_min, -12.5);
    EXPECT_EQ(m->mit.p_max, 12.5);
    EXPECT_EQ(m->mit.v_min, -r.v) << r.name;
    EXPECT_EQ(m->mit.v_max, r.v) << r.name;
    EXPECT_EQ(m->mit.t_min, -r.t) << r.name;
    EXPECT_EQ(m->mit.t_max, r.t) << r.name;
    EXPECT_EQ(m->mit.kp_min, 0.0);
    EXPECT_EQ(m->mit.kp_max, 500.0);
    EXPECT_EQ(m->mit.kd_min, 0.0);
    EXPECT_EQ(m->mit.kd_max, 5.0);
    EXPECT_NE(std::string(m->source), "");
  }
  // the Open Source Leg's TMOTOR_MODELS: 21 pole pairs, 9:1 for the AK80-9 and the AK10-9
  EXPECT_EQ(find_model("AK80-9")->pole_pairs, 21);
  EXPECT_EQ(find_model("AK10-9")->gear_ratio, 9.0);
  EXPECT_EQ(find_model("ak80-9"), find_model("AK80-9")) << "case-insensitive";
  EXPECT_EQ(find_model("AK80-10"), nullptr);
  EXPECT_EQ(model_names(), "AK10-9, AK60-6, AK70-10, AK80-6, AK80-9, AK80-64");
}

TEST(TmotorMit, SpecialFramesAreTheManualsBytes) {
  // manual p. 48 ("Special CAN code"); TMotorCANControl CAN_Manager.power_on / power_off / zero
  const std::vector<int> enter = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFC};
  const std::vector<int> exit = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFD};
  const std::vector<int> zero = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFE};
  const CanFrame e = special_frame(1, Special::kEnterMotorMode);
  EXPECT_EQ(bytes(e), enter);
  EXPECT_EQ(bytes(special_frame(1, Special::kExitMotorMode)), exit);
  EXPECT_EQ(bytes(special_frame(1, Special::kSetZero)), zero);
  EXPECT_EQ(e.id, 1u);  // manual p. 48: identifier = the motor id (default 1), standard frame
  EXPECT_FALSE(e.extended);
  Special s;
  ASSERT_TRUE(is_special(special_frame(7, Special::kSetZero), &s));
  EXPECT_EQ(s, Special::kSetZero);
  MitCommand c;
  EXPECT_FALSE(unpack_command(ak80_9(), e, c)) << "a special frame is not a command";
}

TEST(TmotorMit, CommandFramesMatchTheManualsRoutineAndTmotorCanControl) {
  // Expected bytes worked out with the manual's float_to_uint (p. 51: floor((x - min) 2^bits / span))
  // and byte layout (p. 49), which TMotorCANControl's CAN_Manager.float_to_uint / MIT_controller
  // give too for these in-range values (the two differ only at the top of a range, see below):
  //  p = 0:  12.5 * 65536 / 25 = 32768 = 0x8000;  v = 0: 50 * 4096 / 100 = 2048 = 0x800;
  //  t = 0: 18 * 4096 / 36 = 2048 = 0x800 (so zero torque is sent as code 2048).
  EXPECT_EQ(bytes(command_frame(ak80_9(), 1, {0, 0, 0, 0, 0})),
            (std::vector<int>{0x80, 0x00, 0x80, 0x00, 0x00, 0x00, 0x08, 0x00}));
  //  p = 1: 13.5 * 2621.44 = 35389.44 -> 35389 = 0x8A3D; v = -2: 48 * 40.96 = 1966.08 -> 0x7AE;
  //  kp = 50: 50 * 8.192 = 409.6 -> 0x199; kd = 1: 819.2 -> 0x333; t = 3: 21 * 113.78 = 2389.3 -> 0x955
  EXPECT_EQ(bytes(command_frame(ak80_9(), 1, {1.0, -2.0, 50.0, 1.0, 3.0})),
            (std::vector<int>{0x8A, 0x3D, 0x7A, 0xE1, 0x99, 0x33, 0x39, 0x55}));
  //  AK10-9 (torque +-65 N m): p = -3.2 -> 24379 = 0x5F3B; v = 7.5 -> 2355 = 0x933; kp = 120 -> 983
  //  = 0x3D7; kd = 2.5 -> 2048 = 0x800; t = -40 -> 25 * 4096 / 130 = 787.7 -> 787 = 0x313
  EXPECT_EQ(bytes(command_frame(find_model("AK10-9")->mit, 3, {-3.2, 7.5, 120.0, 2.5, -40.0})),
            (std::vector<int>{0x5F, 0x3B, 0x93, 0x33, 0xD7, 0x80, 0x03, 0x13}));
  const CanFrame f = command_frame(ak80_9(), 5, {});
  EXPECT_EQ(f.id, 5u);
  EXPECT_EQ(f.dlc, 8);
  EXPECT_FALSE(f.extended);
}

TEST(TmotorMit, SaturatesAtTheRangeEnds) {
  const MitRanges& r = ak80_9();
  // At the top the manual's formula gives 2^bits (65536 would wrap to 0x00 0x00: the bottom of the
  // range); TMotorCANControl clamps x to max - 2 LSB (65534). Here: the top code, 2^bits - 1.
  EXPECT_EQ(bytes(command_frame(r, 1, {12.5, 50.0, 500.0, 5.0, 18.0})),
            (std::vector<int>{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}));
  EXPECT_EQ(bytes(command_frame(r, 1, {1e9, 1e9, 1e9, 1e9, 1e9})), bytes(command_frame(r, 1, {12.5, 50, 500, 5, 18})));
  EXPECT_EQ(bytes(command_frame(r, 1, {-12.5, -50.0, 0.0, 0.0, -18.0})),
            (std::vector<int>{0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}));
  EXPECT_EQ(bytes(command_frame(r, 1, {-1e9, -1e9, -5.0, -1.0, -1e9})), bytes(command_frame(r, 1, {-12.5, -50, 0, 0, -18})));
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(encode(inf, -18, 18, 12), 4095u);
  EXPECT_EQ(encode(-inf, -18, 18, 12), 0u);
  // NaN: the code of the in-range value nearest 0 (zero torque, zero gain), never an arbitrary one
  EXPECT_EQ(encode(nan, -18, 18, 12), 2048u);
  EXPECT_EQ(encode(nan, 0, 500, 12), 0u);
  EXPECT_EQ(encode(nan, 1, 2, 12), 0u);
  EXPECT_EQ(bytes(command_frame(r, 1, {nan, nan, nan, nan, nan})), bytes(command_frame(r, 1, {0, 0, 0, 0, 0})));
  EXPECT_EQ(decode(0, -18, 18, 12), -18.0);
  EXPECT_EQ(decode(4095, -18, 18, 12), 18.0);
  EXPECT_EQ(decode(65535, -12.5, 12.5, 16), 12.5);
  EXPECT_EQ(decode(99999, -12.5, 12.5, 16), 12.5) << "an impossible code saturates";
}

TEST(TmotorMit, RoundTripsOverTheWholeRange) {
  for (const AkModel& m : models()) {
    const MitRanges& r = m.mit;
    const struct {
      double lo, hi;
      int bits;
    } fields[] = {{r.p_min, r.p_max, 16}, {r.v_min, r.v_max, 12}, {r.kp_min, r.kp_max, 12},
                  {r.kd_min, r.kd_max, 12}, {r.t_min, r.t_max, 12}};
    for (const auto& fd : fields) {
      const std::uint32_t top = (1u << fd.bits) - 1;
      // every code decodes and encodes back to itself
      for (std::uint32_t u = 0; u <= top; ++u) ASSERT_EQ(encode(decode(u, fd.lo, fd.hi, fd.bits), fd.lo, fd.hi, fd.bits), u) << m.name;
      // every value comes back within one step span / 2^bits (the encoder truncates)
      const double lsb = (fd.hi - fd.lo) / static_cast<double>(1u << fd.bits);
      double worst = 0;
      for (int i = 0; i <= 100000; ++i) {
        const double x = fd.lo + (fd.hi - fd.lo) * i / 100000.0;
        const double e = std::fabs(decode(encode(x, fd.lo, fd.hi, fd.bits), fd.lo, fd.hi, fd.bits) - x);
        worst = std::max(worst, e);
      }
      EXPECT_LT(worst, lsb) << m.name << " bits " << fd.bits;
      EXPECT_GT(worst, 0.5 * lsb) << m.name << ": truncation errs by most of a step somewhere";
    }
  }
  // the command frame and the motor side's unpacking agree field by field (within the same step)
  const MitRanges& r = ak80_9();
  const MitCommand c{0.37, -11.1, 42.0, 0.8, -6.25};
  MitCommand d;
  ASSERT_TRUE(unpack_command(r, command_frame(r, 1, c), d));
  EXPECT_NEAR(d.p_des, c.p_des, 25.0 / 65536);
  EXPECT_NEAR(d.v_des, c.v_des, 100.0 / 4096);
  EXPECT_NEAR(d.kp, c.kp, 500.0 / 4096);
  EXPECT_NEAR(d.kd, c.kd, 5.0 / 4096);
  EXPECT_NEAR(d.t_ff, c.t_ff, 36.0 / 4096);
}

TEST(TmotorMit, DecodesRepliesAsTheManualsUnpackRoutine) {
  // manual p. 51 unpack_reply: id = d[0], p = d[1] d[2], v = d[3] << 4 | d[4] >> 4,
  // i = (d[4] & 0xF) << 8 | d[5]; uint_to_float(x) = min + x span / (2^bits - 1); p. 49: d[6]
  // temperature, d[7] error code (DLC 8; the original 6-byte reply has neither).
  CanFrame f;
  f.id = 0;
  f.dlc = 8;
  const std::uint8_t d[8] = {0x01, 0x8A, 0x3D, 0x7A, 0xE9, 0x55, 0x2D, 0x00};
  for (int i = 0; i < 8; ++i) f.data[i] = d[i];
  MitReply r;
  ASSERT_TRUE(unpack_reply(ak80_9(), f, r));
  EXPECT_EQ(r.motor_id, 1);
  EXPECT_EQ(r.p_code, 0x8A3D);
  EXPECT_EQ(r.v_code, 0x7AE);
  EXPECT_EQ(r.t_code, 0x955);
  EXPECT_DOUBLE_EQ(r.position, -12.5 + 35389.0 * 25.0 / 65535.0);
  EXPECT_DOUBLE_EQ(r.velocity, -50.0 + 1966.0 * 100.0 / 4095.0);
  EXPECT_DOUBLE_EQ(r.torque, -18.0 + 2389.0 * 36.0 / 4095.0);
  EXPECT_TRUE(r.has_status);
  EXPECT_EQ(r.temperature_raw, 45);
  EXPECT_EQ(r.error, 0);
  // 6-byte reply: no status
  f.dlc = 6;
  ASSERT_TRUE(unpack_reply(ak80_9(), f, r));
  EXPECT_FALSE(r.has_status);
  EXPECT_EQ(r.temperature_raw, 0);
  // not a reply
  f.dlc = 7;
  EXPECT_FALSE(unpack_reply(ak80_9(), f, r));
  f.dlc = 8;
  f.extended = true;
  EXPECT_FALSE(unpack_reply(ak80_9(), f, r));
  // the motor side's reply_frame is the inverse (codes exact)
  const CanFrame g = reply_frame(ak80_9(), 0, 1, r.position, r.velocity, r.torque, 45, 6);
  MitReply s;
  ASSERT_TRUE(unpack_reply(ak80_9(), g, s));
  EXPECT_EQ(s.p_code, 0x8A3D);
  EXPECT_EQ(s.v_code, 0x7AE);
  EXPECT_EQ(s.t_code, 0x955);
  EXPECT_EQ(s.error, 6);
  EXPECT_STREQ(error_name(6), "phase current unbalance");
  EXPECT_STREQ(error_name(1), "over temperature");
  EXPECT_STREQ(error_name(0), "no fault");
  EXPECT_STREQ(error_name(77), "unknown");
}

TEST(TmotorServo, CurrentFramesCarryTheManualsPayloads) {
  // manual p. 34: current loop, int32 of A x 1000 big-endian, extended id = id | 1 << 8; p. 44 gives
  // the payload of 5 A as 00 00 13 88 and of -5 A as FF FF EC 78 (serial examples, same int32 x 1000)
  const CanFrame a = servo_set_current(1, 5.0);
  EXPECT_TRUE(a.extended);
  EXPECT_EQ(a.id, 0x101u);
  EXPECT_EQ(bytes(a), (std::vector<int>{0x00, 0x00, 0x13, 0x88}));
  EXPECT_EQ(bytes(servo_set_current(1, -5.0)), (std::vector<int>{0xFF, 0xFF, 0xEC, 0x78}));
  // saturation at the manual's +-60 A ("-60000-60000 represents -60-60A"); NaN is 0 A
  EXPECT_EQ(bytes(servo_set_current(1, 1e6)), bytes(servo_set_current(1, 60.0)));
  EXPECT_EQ(bytes(servo_set_current(1, 60.0)), (std::vector<int>{0x00, 0x00, 0xEA, 0x60}));
  EXPECT_EQ(bytes(servo_set_current(1, std::nan(""))), (std::vector<int>{0, 0, 0, 0}));
  const CanFrame b = servo_set_current_brake(104, 2.5);
  EXPECT_EQ(b.id, 0x268u);  // 104 | 2 << 8
  EXPECT_EQ(bytes(b), (std::vector<int>{0x00, 0x00, 0x09, 0xC4}));
  EXPECT_EQ(bytes(servo_set_current_brake(1, -3.0)), (std::vector<int>{0, 0, 0, 0})) << "a brake current is >= 0";
}

TEST(TmotorServo, VelocityPositionOriginAndPowerFrames) {
  // p. 36: int32 ERPM, +-100000; id | 3 << 8
  const CanFrame v = servo_set_rpm(1, -12000.0);
  EXPECT_EQ(v.id, 0x301u);
  EXPECT_EQ(bytes(v), (std::vector<int>{0xFF, 0xFF, 0xD1, 0x20}));
  EXPECT_EQ(bytes(servo_set_rpm(1, 5e5)), (std::vector<int>{0x00, 0x01, 0x86, 0xA0}));
  // position: TMotorCANControl's comm_can_set_pos (deg x 1e6); the Open Source Leg's 10 counts/deg
  EXPECT_EQ(servo_set_position(2, 0.0).id, 0x402u);
  EXPECT_EQ(bytes(servo_set_position(2, 90.0)), (std::vector<int>{0x05, 0x5D, 0x4A, 0x80}));  // 90 000 000
  EXPECT_EQ(bytes(servo_set_position(2, -90.0, 10.0)), (std::vector<int>{0xFF, 0xFF, 0xFC, 0x7C}));  // -900
  // origin: one byte (TMotorCANControl: 0 temporary, 1 permanent, 2 default), id | 5 << 8
  const CanFrame o = servo_set_origin(1, 1);
  EXPECT_EQ(o.id, 0x501u);
  EXPECT_EQ(bytes(o), (std::vector<int>{0x01}));
  // power on/off as the Open Source Leg's CANManagerServo sends them: extended, id = the motor id
  const CanFrame on = servo_power_on(104);
  EXPECT_TRUE(on.extended);
  EXPECT_EQ(on.id, 104u);
  EXPECT_EQ(bytes(on), (std::vector<int>{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFC}));
  EXPECT_EQ(servo_power_off(104).data[7], 0xFD);
}

TEST(TmotorServo, DecodesStatusFrames) {
  // manual p. 39 (and the Open Source Leg's parse_servo_message): int16 position x 0.1 deg, int16
  // speed x 10 ERPM, int16 current x 0.01 A, temperature, error code
  CanFrame f;
  f.extended = true;
  f.id = 0x2901;  // the identifier's low byte is the motor id
  f.dlc = 8;
  const std::uint8_t d[8] = {0x03, 0xE8, 0xFF, 0x9C, 0x01, 0xF4, 0x1E, 0x00};
  for (int i = 0; i < 8; ++i) f.data[i] = d[i];
  ServoStatus s;
  ASSERT_TRUE(unpack_servo_status(f, s));
  EXPECT_EQ(s.motor_id, 1);
  EXPECT_DOUBLE_EQ(s.position_deg, 100.0);
  EXPECT_DOUBLE_EQ(s.velocity_erpm, -1000.0);
  EXPECT_DOUBLE_EQ(s.current_a, 5.0);
  EXPECT_EQ(s.temperature_c, 30);
  EXPECT_EQ(s.error, 0);
  f.data[6] = 0xEC;  // the manual's int8: -20 deg C (the Open Source Leg would read 236)
  ASSERT_TRUE(unpack_servo_status(f, s));
  EXPECT_EQ(s.temperature_c, -20);
  f.data[0] = 0x83;  // -32000 -> -3200 deg
  f.data[1] = 0x00;
  ASSERT_TRUE(unpack_servo_status(f, s));
  EXPECT_DOUBLE_EQ(s.position_deg, -3200.0);
  f.extended = false;
  EXPECT_FALSE(unpack_servo_status(f, s));
  // 1000 ERPM of an AK80-9 (21 pole pairs, 9:1): 1000 2 pi / (60 21 9) = 0.5541 rad/s at the output
  EXPECT_NEAR(erpm_to_output_rad_s(*find_model("AK80-9"), 1000.0), 0.55408, 1e-5);
  EXPECT_TRUE(std::isnan(erpm_to_output_rad_s(*find_model("AK70-10"), 1000.0)));
}

}  // namespace
}  // namespace tandem::runtime::tmotor
