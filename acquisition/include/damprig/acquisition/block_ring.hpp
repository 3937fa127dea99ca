#pragma once
// A bounded single-producer/single-consumer ring of driver reads. The reader thread never
// waits for the writer: when the ring is full it reports that instead of blocking, and the
// caller turns the dropped block into an exact gap record. The writer may sleep on an empty
// ring (wait_for_data) and is woken by the next push, so an idle recorder costs no polling.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <vector>

#include "damprig/common/driver.hpp"

namespace damprig::acquisition {

/// One driver read in flight between the reader and the writer thread.
struct RingItem {
  ReadResult result;
  SignalBlock block;
};

/// Lock-free SPSC ring with `capacity` slots. Slots (and their SignalBlock buffers) are
/// reused, so after warm-up neither side allocates as long as block sizes do not grow.
class BlockRing {
 public:
  explicit BlockRing(std::size_t capacity) : slots_(capacity + 1) {}

  /// Producer: the slot to fill, or nullptr when the ring is full.
  RingItem* begin_push() noexcept {
    const std::size_t h = head_.load(std::memory_order_relaxed);
    const std::size_t next = (h + 1) % slots_.size();
    if (next == tail_.load(std::memory_order_acquire)) return nullptr;
    return &slots_[h];
  }
  /// Producer: publishes the slot returned by begin_push() and wakes a waiting consumer.
  void end_push() noexcept {
    const std::size_t h = head_.load(std::memory_order_relaxed);
    head_.store((h + 1) % slots_.size(), std::memory_order_release);
    // Pairs with the fence in wait_for_data(): either the consumer sees the new head, or
    // this sees it waiting and wakes it. A consumer that is busy costs no syscall here.
    std::atomic_thread_fence(std::memory_order_seq_cst);
    if (waiting_.load(std::memory_order_relaxed)) notify();
  }
  /// Wakes a consumer blocked in wait_for_data() (e.g. because the producer has finished).
  void notify() noexcept {
    std::lock_guard lock(mutex_);
    cv_.notify_one();
  }
  /// Consumer: returns once a slot is filled, notify() is called or `timeout` has passed.
  void wait_for_data(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    waiting_.store(true, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_seq_cst);
    if (tail_.load(std::memory_order_relaxed) == head_.load(std::memory_order_acquire)) {
      cv_.wait_for(lock, timeout);
    }
    waiting_.store(false, std::memory_order_relaxed);
  }
  /// Consumer: the oldest filled slot, or nullptr when empty.
  RingItem* front() noexcept {
    const std::size_t t = tail_.load(std::memory_order_relaxed);
    if (t == head_.load(std::memory_order_acquire)) return nullptr;
    return &slots_[t];
  }
  /// Consumer: releases the slot returned by front().
  void pop() noexcept {
    const std::size_t t = tail_.load(std::memory_order_relaxed);
    tail_.store((t + 1) % slots_.size(), std::memory_order_release);
  }
  std::size_t capacity() const noexcept { return slots_.size() - 1; }

 private:
  std::vector<RingItem> slots_;
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
  alignas(64) std::atomic<bool> waiting_{false};
  std::mutex mutex_;
  std::condition_variable cv_;
};

}  // namespace damprig::acquisition
