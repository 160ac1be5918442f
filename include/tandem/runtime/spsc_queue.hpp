// Lock-free single-producer / single-consumer ring buffer (docs/runtime.md, "Logging").
//
// The producer is the control thread, the consumer a writer thread. push() never blocks and never
// allocates: when the queue is full the element is dropped and counted (dropped()), so the control
// loop never waits for the disk. The storage is allocated once, in the constructor.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <stdexcept>

namespace tandem::runtime {

template <typename T>
class SpscQueue {
 public:
  /// `capacity` is rounded up to a power of two (>= 2).
  explicit SpscQueue(std::size_t capacity) {
    if (capacity < 2 || capacity > (std::size_t(1) << 30))
      throw std::invalid_argument("SpscQueue: capacity must be in [2, 2^30]");
    std::size_t c = 2;
    while (c < capacity) c <<= 1;
    mask_ = c - 1;
    buf_ = std::make_unique<T[]>(c);
  }
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  std::size_t capacity() const { return mask_ + 1; }

  /// Producer side. false (and dropped() + 1) when full; never blocks.
  bool push(const T& v) {
    const std::uint64_t h = head_.load(std::memory_order_relaxed);
    if (h - tail_cache_ > mask_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (h - tail_cache_ > mask_) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
    }
    buf_[h & mask_] = v;
    head_.store(h + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side. false when empty.
  bool pop(T& out) {
    const std::uint64_t t = tail_.load(std::memory_order_relaxed);
    if (t == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (t == head_cache_) return false;
    }
    out = buf_[t & mask_];
    tail_.store(t + 1, std::memory_order_release);
    return true;
  }

  std::uint64_t pushed() const { return head_.load(std::memory_order_acquire); }
  std::uint64_t popped() const { return tail_.load(std::memory_order_acquire); }
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::size_t size() const { return static_cast<std::size_t>(pushed() - popped()); }

 private:
  static constexpr std::size_t kLine = 64;
  std::unique_ptr<T[]> buf_;
  std::size_t mask_ = 0;
  alignas(kLine) std::atomic<std::uint64_t> head_{0};  // written by the producer
  std::uint64_t tail_cache_ = 0;                       // producer's copy of tail_
  alignas(kLine) std::atomic<std::uint64_t> tail_{0};  // written by the consumer
  std::uint64_t head_cache_ = 0;                       // consumer's copy of head_
  alignas(kLine) std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace tandem::runtime
