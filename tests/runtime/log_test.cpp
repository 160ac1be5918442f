#include "tandem/runtime/log.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "tandem/io/errors.hpp"
#include "test_util.hpp"

namespace tandem::runtime {
namespace {

std::string tmp(const std::string& name) {
  return test::temp_path(name);
}

std::vector<LogRecord> sample_records(std::size_t n) {
  std::vector<LogRecord> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    LogRecord& r = v[i];
    r.kind = i % 7 == 3 ? 1u : 0u;
    r.tick = i * 3 + 1;
    r.seq = static_cast<std::uint32_t>(i);
    r.t = 1e-3 * static_cast<double>(i) + 1.0 / 3.0;
    for (int j = 0; j < kMaxHumanJoints; ++j) {
      r.human_angle[j] = std::sin(static_cast<double>(i + static_cast<std::size_t>(j)));
      r.human_velocity[j] = std::nextafter(1.0, 2.0) * static_cast<double>(j);
      r.human_accel[j] = -0.0;
    }
    // values a text log would not reproduce: NaN payloads, infinities, denormals, -0
    r.thigh_angle = std::numeric_limits<double>::quiet_NaN();
    r.load_fz = -std::numeric_limits<double>::infinity();
    r.motor_angle = std::numeric_limits<double>::denorm_min() * static_cast<double>(i);
    r.motor_velocity = 1e308;
    r.estop = i % 2 ? 1u : 0u;
    r.faults = 0xdeadbeefu ^ static_cast<std::uint32_t>(i);
    r.torque = 0.1 + static_cast<double>(i);
    r.phase = -1 + static_cast<std::int32_t>(i % 5);
    r.latency_ns = -17 + static_cast<std::int64_t>(i);
    r.finish_ns = 123456789;
    r.supervisor_mode = static_cast<std::uint32_t>(i % 6);
  }
  return v;
}

void expect_same_records(const std::vector<LogRecord>& a, const std::vector<LogRecord>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    ASSERT_EQ(std::memcmp(&a[i], &b[i], offsetof(LogRecord, checksum)), 0) << "record " << i << " differs";
}

TEST(RunLog, WriterThreadRoundTripIsBitExact) {
  const std::string p = tmp("roundtrip.tlog");
  const std::vector<LogRecord> recs = sample_records(5000);
  const LogHeader h = make_header(1000, true, "clme", "sim", "0123456789abcdef", "params/x.json");
  {
    LogWriter w(p, h, 64);  // small queue: the test producer waits for room (it is not a control thread)
    for (const LogRecord& r : recs)
      while (!w.push(r)) std::this_thread::yield();
    w.close();
    EXPECT_EQ(w.written(), recs.size());
  }
  const Log log = read_log(p);
  EXPECT_EQ(log.header.record_count, recs.size());
  EXPECT_EQ(log.header.version, kLogVersion);
  EXPECT_EQ(log.header.rate_hz, 1000.0);
  EXPECT_EQ(log.header.flags, kLogFlagVirtualClock);
  EXPECT_STREQ(log.header.controller, "clme");
  EXPECT_STREQ(log.header.backend, "sim");
  EXPECT_STREQ(log.header.params_hash, "0123456789abcdef");
  expect_same_records(recs, log.records);
  // a NaN survives with its bits
  std::uint64_t a, b;
  std::memcpy(&a, &recs[9].thigh_angle, 8);
  std::memcpy(&b, &log.records[9].thigh_angle, 8);
  EXPECT_EQ(a, b);
  // and write_log of what was read gives the same bytes
  const std::string p2 = tmp("roundtrip2.tlog");
  write_log(p2, log.header, log.records);
  std::ifstream f1(p, std::ios::binary), f2(p2, std::ios::binary);
  const std::string s1((std::istreambuf_iterator<char>(f1)), {}), s2((std::istreambuf_iterator<char>(f2)), {});
  EXPECT_EQ(s1, s2);
}

TEST(RunLog, SampleAndCommandConversionsRoundTrip) {
  Sample<double> s;
  s.t = 0.25;
  s.seq = 7;
  s.human_angle[1] = 0.5;
  s.human_velocity[5] = -2;
  s.human_accel[2] = 3;
  s.thigh_angle = 0.1;
  s.load_fz = 700;
  s.motor_angle = 40;
  s.motor_velocity = -3;
  s.estop = true;
  Command<double> c;
  c.torque = 12.5;
  c.ref_angle = 0.3;
  c.ref_velocity = 1.5;
  c.faults = kFaultTorqueLimited;
  c.raw_angle = 0.31;
  c.speed = 1.2;
  c.phase = 3;
  c.heel_strike = true;
  LogRecord r;
  fill_sample(r, s);
  fill_command(r, c);
  const Sample<double> s2 = sample_of(r);
  const Command<double> c2 = command_of(r);
  EXPECT_EQ(std::memcmp(&s, &s2, sizeof(s)), 0);
  EXPECT_EQ(c2.torque, c.torque);
  EXPECT_EQ(c2.ref_angle, c.ref_angle);
  EXPECT_EQ(c2.faults, c.faults);
  EXPECT_EQ(c2.phase, 3);
  EXPECT_TRUE(c2.heel_strike);
}

std::string bytes_of(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), {});
}
void put(const std::string& p, const std::string& b) {
  std::ofstream f(p, std::ios::binary);
  f << b;
}
void expect_error(const std::string& p, const std::string& fragment) {
  try {
    (void)read_log(p);
    ADD_FAILURE() << "read_log accepted " << p << " (expected: " << fragment << ")";
  } catch (const io::DataError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << "the message names the file: " << e.what();
  }
}

TEST(RunLog, DamagedFilesAreRejectedWithClearErrors) {
  const std::string good = tmp("good.tlog");
  write_log(good, make_header(500, false, "clme", "sim", "h", "p"), sample_records(10));
  const std::string b = bytes_of(good);
  ASSERT_EQ(b.size(), 256u + 10u * 312u);
  const std::string p = tmp("bad.tlog");

  put(p, b.substr(0, b.size() - 100));
  expect_error(p, "truncated: 212 bytes of a partial record at byte offset 3064");
  put(p, b.substr(0, b.size() - 312));
  expect_error(p, "the header says 10 records, the file holds 9");
  put(p, b.substr(0, 100));
  expect_error(p, "shorter than the 256-byte header");
  std::string c = b;
  c[256 + 4 * 312 + 50] ^= 0x01;  // one bit in record 4
  put(p, c);
  expect_error(p, "corrupt record 4 at byte offset 1504: checksum mismatch");
  c = b;
  c[0] = 'X';
  put(p, c);
  expect_error(p, "bad magic");
  c = b;
  c[8] = 2;  // version
  put(p, c);
  expect_error(p, "unsupported log version 2");
  c = b;
  std::memset(&c[32], 0xff, 8);  // record_count = kLogUnclosed
  put(p, c);
  expect_error(p, "not closed by its writer");
  expect_error(tmp("does_not_exist.tlog"), "cannot open");
}

TEST(RunLog, WriterRefusesAnUnwritablePath) {
  EXPECT_THROW(LogWriter("/nonexistent_dir/x.tlog", make_header(1, false, "", "", "", "")), io::DataError);
}

}  // namespace
}  // namespace tandem::runtime
