// A run log whose header holds an impossible control rate (NaN, 0, negative, 1e300) is an error
// naming the file, before a replay runs at that rate (it used to be read and used).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "tandem/io/errors.hpp"
#include "tandem/runtime/log.hpp"
#include "test_util.hpp"

namespace tandem::runtime {
namespace {

TEST(RunLogHeader, ImpossibleControlRateIsANamedError) {
  const std::string p = test::temp_path("rate.tlog");
  std::vector<LogRecord> recs(2);
  write_log(p, make_header(100, true, "fsm", "sim", "0123456789abcdef", "x.json"), recs);
  EXPECT_EQ(read_log(p).header.rate_hz, 100.0);
  std::string bytes;
  {
    std::ifstream f(p, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(f), {});
  }
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), 0.0, -100.0, 1e300, std::numeric_limits<double>::infinity()}) {
    std::string b = bytes;
    std::memcpy(&b[offsetof(LogHeader, rate_hz)], &bad, sizeof bad);
    const std::string q = test::temp_path("bad_rate.tlog");
    std::ofstream(q, std::ios::binary | std::ios::trunc) << b;
    try {
      (void)read_log(q);
      ADD_FAILURE() << "rate " << bad << " accepted";
    } catch (const io::DataError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(q), std::string::npos) << m;
      EXPECT_NE(m.find("control rate"), std::string::npos) << m;
      EXPECT_NE(m.find("(0, 1e6] Hz"), std::string::npos) << m;
    }
  }
}

TEST(RunLogHeader, WriterCanRefuseAnExistingFile) {
  const std::string p = test::temp_path("exists.tlog");
  std::ofstream(p) << "keep";
  try {
    LogWriter w(p, make_header(100, true, "", "", "", ""), 16, false);
    ADD_FAILURE() << "opened";
  } catch (const io::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("exists"), std::string::npos) << e.what();
  }
  std::ifstream f(p);
  std::string s;
  f >> s;
  EXPECT_EQ(s, "keep");
}

}  // namespace
}  // namespace tandem::runtime
