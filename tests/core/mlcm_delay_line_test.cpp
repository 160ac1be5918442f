// The delay line of the motion lag (paper 2, Sec. III-A.4): tau = (L - 1) / f_c for an array of L.
#include "tandem/core/delay_line.hpp"

#include "test_util.hpp"

namespace tandem {
namespace {

template <typename S>
class MlcmDelayLine : public ::testing::Test {};
TYPED_TEST_SUITE(MlcmDelayLine, test::Scalars);

TYPED_TEST(MlcmDelayLine, IntegerLagIsExactlyLMinusOneSamples) {
  using S = TypeParam;
  DelayLine<S> d;
  ASSERT_TRUE(d.configure(64).ok());
  for (int i = 0; i < 200; ++i) {
    d.push(S(i));
    // The paper's array of length L outputs D_L, the sample L-1 cycles old.
    for (int L = 1; L <= 64 && L - 1 <= i; ++L) ASSERT_EQ(d.at(S(L - 1)), S(i - (L - 1))) << "i=" << i << " L=" << L;
  }
  // At f_c = 100 Hz, L = 29 gives tau = 0.28 s: 28 samples back.
  EXPECT_EQ(d.at(S(28)), S(199 - 28));
  EXPECT_EQ(d.back(28), S(199 - 28));
}

TYPED_TEST(MlcmDelayLine, FractionalLagInterpolatesLinearly) {
  using S = TypeParam;
  DelayLine<S> d;
  ASSERT_TRUE(d.configure(16).ok());
  for (int i = 0; i < 10; ++i) d.push(S(i * i));  // 0 1 4 9 16 25 36 49 64 81 (newest)
  // 2.25 back from 81: between 49 (k=2) and 36 (k=3): 49 + 0.25*(36 - 49) = 45.75
  EXPECT_NEAR(double(d.at(S(2.25))), 45.75, test::tol<S>(1e-12, 1e-5));
  EXPECT_NEAR(double(d.at(S(0.5))), 72.5, test::tol<S>(1e-12, 1e-5));
  // a slowly changing lag gives a continuous output: no step larger than the signal's own slope
  S prev = d.at(S(2));
  for (int k = 1; k <= 100; ++k) {
    const S cur = d.at(S(2) + S(k) * S(0.01));
    EXPECT_LE(double(std::abs(cur - prev)), 0.14 + 1e-4);  // slope 13 per sample x 0.01
    prev = cur;
  }
}

TYPED_TEST(MlcmDelayLine, ClampsToTheOldestSampleAndWraps) {
  using S = TypeParam;
  DelayLine<S> d;
  ASSERT_TRUE(d.configure(8).ok());
  EXPECT_EQ(d.at(S(3)), S(0));  // empty
  for (int i = 0; i < 3; ++i) d.push(S(10 + i));
  EXPECT_EQ(d.at(S(50)), S(10));  // fewer samples than the lag: the oldest one
  EXPECT_EQ(d.at(S(-1)), S(12));
  EXPECT_EQ(d.at(std::numeric_limits<S>::quiet_NaN()), S(12));
  for (int i = 3; i < 20; ++i) d.push(S(10 + i));
  EXPECT_EQ(d.size(), 8);
  EXPECT_EQ(d.at(S(7)), S(22));  // newest 29, 7 back
  EXPECT_EQ(d.at(S(100)), S(22));
  d.reset();
  EXPECT_TRUE(d.empty());
  d.push(S(5));
  EXPECT_EQ(d.at(S(4)), S(5));
}

TYPED_TEST(MlcmDelayLine, RejectsNonsensicalCapacity) {
  using S = TypeParam;
  DelayLine<S> d;
  EXPECT_FALSE(d.configure(1).ok());
  EXPECT_FALSE(d.configure(kMaxDelayLineCapacity + 1).ok());
}

TYPED_TEST(MlcmDelayLine, PushAndReadDoNotAllocate) {
  using S = TypeParam;
  DelayLine<S> d;
  ASSERT_TRUE(d.configure(500).ok());
  test::AllocationCounter guard;
  S acc = 0;
  for (int i = 0; i < 5000; ++i) {
    d.push(S(i));
    acc += d.at(S(123.4));
  }
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_GT(double(acc), 0.0);
}

}  // namespace
}  // namespace tandem
