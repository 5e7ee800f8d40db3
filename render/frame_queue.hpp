#pragma once
// A bounded queue of frame buffers between one drawing thread and one
// encoding thread: every slot is allocated at construction, frames pass in
// order, and either side can stop the other. The drawer fills a free slot
// and pushes it; the encoder takes the oldest filled slot and releases it.
// When the drawer is `Finish`ed the encoder drains what is left; when the
// encoder `Abort`s (it failed), the drawer's next AcquireFree returns null.

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <vector>

namespace nmpc {

class FrameQueue {
 public:
  FrameQueue(int slots, std::size_t bytes_per_frame);

  // Drawing side. AcquireFree blocks until a slot is free; null after Abort.
  std::uint8_t* AcquireFree();
  void PushFilled();
  void Finish();  // no more frames

  // Encoding side. AcquireFilled blocks until a frame is there; null once
  // the drawer has finished and every frame is taken, or after Abort.
  const std::uint8_t* AcquireFilled();
  void ReleaseFilled();
  void Abort();

 private:
  std::vector<std::vector<std::uint8_t>> slots_;
  std::mutex mutex_;
  std::condition_variable changed_;
  long pushed_ = 0, released_ = 0;  // frames pushed by the drawer, released by the encoder
  bool finished_ = false, aborted_ = false;
};

}  // namespace nmpc
