// The motion lag of MLCM as a delay line (paper 2, Sec. III-A.4), O(1) per step.
//
// The paper keeps an array D of length L and copies D[1..L-1] to D[2..L] every control cycle (O(L)),
// so that D_L is the hip angle (L-1) samples ago: tau = (L-1)/f_c. Here the same history lives in a
// ring buffer of fixed maximum storage (no heap at all: the core runs on a microcontroller) whose
// used length is set at configure time from the largest lag and the control rate; push() and at()
// cost O(1).
//
// at(k) returns the sample k steps back (k = 0 is the newest), so the paper's D_L is at(L-1).
// Fractional k interpolates linearly between the two neighbouring samples, so a lag that changes
// smoothly gives a delayed signal that changes smoothly (no jump of a whole sample).
#pragma once

#include <cmath>
#include <array>

#include "tandem/core/types.hpp"

namespace tandem {

/// Largest capacity configure() accepts (samples), and the fixed storage of every delay line:
/// 1.024 s at 1 kHz, i.e. the largest MLCM lag (0.39 s) with its 2x headroom up to 1.3 kHz control
/// rates (4 KiB in float). Faster rates fail configure() with a clear message.
inline constexpr int kMaxDelayLineCapacity = 1024;

template <typename S>
class DelayLine {
 public:
  /// Uses `capacity` samples (2..kMaxDelayLineCapacity) of the fixed storage. Not real-time.
  Status configure(int capacity) {
    if (capacity < 2 || capacity > kMaxDelayLineCapacity)
      return Status::fail("delay line capacity: expected 2..1024 samples (max lag x control rate)");
    capacity_ = capacity;
    buf_.fill(S(0));
    reset();
    return Status::success();
  }
  /// Empties the line (no allocation).
  void reset() {
    head_ = capacity() - 1;
    count_ = 0;
  }
  int capacity() const { return capacity_; }
  /// Samples stored so far (saturates at capacity).
  int size() const { return count_; }
  bool empty() const { return count_ == 0; }
  /// Largest lag at() can return without clamping: size() - 1 samples.
  int max_lag() const { return count_ > 0 ? count_ - 1 : 0; }

  /// Appends the newest sample, overwriting the oldest when full. O(1).
  void push(S x) {
    if (capacity_ == 0) return;  // not configured: ignored (configure() is checked at configure time)
    head_ = head_ + 1 == capacity() ? 0 : head_ + 1;
    buf_[static_cast<std::size_t>(head_)] = x;
    if (count_ < capacity()) ++count_;
  }
  /// The sample k steps back (0 = newest), k clamped to 0..max_lag(). 0 when empty.
  S back(int k) const {
    if (count_ == 0) return S(0);
    k = k < 0 ? 0 : (k > count_ - 1 ? count_ - 1 : k);
    int i = head_ - k;
    if (i < 0) i += capacity();
    return buf_[static_cast<std::size_t>(i)];
  }
  /// Overwrites the sample k steps back (0 = newest) if it is stored; O(1). Used to patch a short
  /// input dropout once the input returns.
  void set_back(int k, S x) {
    if (k < 0 || k >= count_) return;
    int i = head_ - k;
    if (i < 0) i += capacity();
    buf_[static_cast<std::size_t>(i)] = x;
  }
  /// The signal `lag` samples back, linearly interpolated for fractional lags; lag clamped to
  /// 0..max_lag() (a non-finite lag reads the newest sample). O(1).
  S at(S lag) const {
    if (!(lag > S(0))) return back(0);  // also NaN
    const S hi = S(max_lag());
    if (lag >= hi) return back(max_lag());
    const int k = static_cast<int>(lag);  // floor, lag > 0
    const S frac = lag - S(k);
    const S a = back(k);
    if (frac == S(0)) return a;
    return a + frac * (back(k + 1) - a);
  }

 private:
  std::array<S, kMaxDelayLineCapacity> buf_{};
  int capacity_ = 0;
  int head_ = -1;  // index of the newest sample
  int count_ = 0;
};

}  // namespace tandem
