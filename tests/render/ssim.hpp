#pragma once
// Structural similarity (Wang, Bovik, Sheikh, Simoncelli 2004) of two RGB
// images of one size: the mean SSIM of the Y', Cb and Cr planes (BT.601),
// weighted 4:1:1 as ffmpeg's ssim filter weights a yuv420p picture's
// planes; each plane's SSIM is the mean over 8x8 windows on a 4-pixel grid
// (ffmpeg's and x264's layout), with the paper's constants K1 = 0.01,
// K2 = 0.03 for 8-bit samples.

#include "tests/render/video_probe.hpp"

namespace nmpc {

struct SsimResult {
  double y = 0.0, cb = 0.0, cr = 0.0;
  double all = 0.0;  // (4 y + cb + cr) / 6
};

// Aborts (a test bug) when the sizes differ or an image is smaller than 8x8.
SsimResult Ssim(const RgbImage& a, const RgbImage& b);

}  // namespace nmpc
