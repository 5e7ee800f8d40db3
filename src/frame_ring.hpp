#pragma once
// A single-producer single-consumer ring of FrameRecords between the
// real-time thread (Push) and the writer thread (Pop). Every slot is sized
// at construction, horizon vectors included, so that Push copies without
// allocating; a full ring drops the record and counts it, and never makes
// the real-time thread wait.

#include <atomic>
#include <cstdint>
#include <vector>

#include "plant/contract.hpp"
#include "src/controller_loop.hpp"

namespace nmpc {

class FrameRing final : public FrameSink {
 public:
  // capacity >= 1 (a contract).
  FrameRing(std::size_t capacity, std::size_t horizon_points) : slots_(capacity) {
    NMPC_DEMAND(capacity >= 1, "FrameRing: capacity {}, must be >= 1", capacity);
    for (FrameRecord& s : slots_) {
      s.predicted_p.assign(horizon_points, 0.0);
      s.predicted_theta.assign(horizon_points, 0.0);
    }
  }
  void Push(const FrameRecord& record) override {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) == slots_.size()) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    slots_[head % slots_.size()] = record;  // same sizes: no allocation
    head_.store(head + 1, std::memory_order_release);
  }
  // The oldest record, if any.
  bool Pop(FrameRecord& out) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    out = slots_[tail % slots_.size()];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::size_t capacity() const { return slots_.size(); }

 private:
  std::vector<FrameRecord> slots_;
  std::atomic<std::size_t> head_{0}, tail_{0};
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace nmpc
