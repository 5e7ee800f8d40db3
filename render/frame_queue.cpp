#include "render/frame_queue.hpp"

#include <fmt/format.h>

#include "plant/contract.hpp"

namespace nmpc {

FrameQueue::FrameQueue(int slots, std::size_t bytes_per_frame) {
  NMPC_DEMAND(slots >= 1 && bytes_per_frame > 0, "FrameQueue: {} slots of {} bytes", slots, bytes_per_frame);
  slots_.assign(static_cast<std::size_t>(slots), std::vector<std::uint8_t>(bytes_per_frame));
}

std::uint8_t* FrameQueue::AcquireFree() {
  std::unique_lock lock(mutex_);
  const long n = static_cast<long>(slots_.size());
  changed_.wait(lock, [&] { return aborted_ || pushed_ - released_ < n; });
  if (aborted_) return nullptr;
  return slots_[static_cast<std::size_t>(pushed_ % n)].data();
}

void FrameQueue::PushFilled() {
  {
    std::lock_guard lock(mutex_);
    ++pushed_;
  }
  changed_.notify_all();
}

void FrameQueue::Finish() {
  {
    std::lock_guard lock(mutex_);
    finished_ = true;
  }
  changed_.notify_all();
}

const std::uint8_t* FrameQueue::AcquireFilled() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return aborted_ || finished_ || pushed_ > released_; });
  if (aborted_ || pushed_ == released_) return nullptr;
  return slots_[static_cast<std::size_t>(released_ % static_cast<long>(slots_.size()))].data();
}

void FrameQueue::ReleaseFilled() {
  {
    std::lock_guard lock(mutex_);
    ++released_;
  }
  changed_.notify_all();
}

void FrameQueue::Abort() {
  {
    std::lock_guard lock(mutex_);
    aborted_ = true;
  }
  changed_.notify_all();
}

}  // namespace nmpc
