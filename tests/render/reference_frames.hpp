#pragma once
// The picture test's reference frames: the fixture run folder
// tests/render/data/swing_up_4s rendered at 1280x720, 30 fps, and ten
// frames spread over it stored as PNG in tests/render/data/reference_frames
// (968 KB). The fixture is the first 4 s of scenarios/swing_up.yaml as
// commit f29f99c runs it: log.csv cut to the columns the renderer reads,
// horizon.csv rounded to 1e-6, timing.csv, scenario.yaml and
// parameters.yaml as written. A fixture, not a fresh run, so that changes
// to the controller leave the test's input alone.

#include <string>
#include <vector>

#include <fmt/format.h>

namespace nmpc {

inline constexpr int kReferenceWidth = 1280, kReferenceHeight = 720, kReferenceFps = 30;

// Ten frames spread over a video of `frames` frames, the first and last
// half a spacing in.
inline std::vector<long> ReferenceFrameIndices(long frames) {
  std::vector<long> v;
  for (long k = 0; k < 10; ++k) v.push_back((2 * k + 1) * frames / 20);
  return v;
}

inline std::string ReferenceFrameName(long index) { return fmt::format("frame_{:03d}.png", index); }

}  // namespace nmpc
