#include "tests/render/ssim.hpp"

#include <cstdio>
#include <cstdlib>
#include <vector>

namespace nmpc {
namespace {

constexpr int kWindow = 8;  // pixels a side
constexpr int kStride = 4;  // between windows
constexpr double kC1 = (0.01 * 255) * (0.01 * 255);
constexpr double kC2 = (0.03 * 255) * (0.03 * 255);

struct Planes {
  int w = 0, h = 0;
  std::vector<double> p[3];  // Y', Cb, Cr
};

Planes ToYCbCr(const RgbImage& im) {
  Planes q;
  q.w = im.width;
  q.h = im.height;
  const size_t n = static_cast<size_t>(im.width) * static_cast<size_t>(im.height);
  for (auto& v : q.p) v.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const double r = im.rgb[3 * i], g = im.rgb[3 * i + 1], b = im.rgb[3 * i + 2];
    q.p[0][i] = 0.299 * r + 0.587 * g + 0.114 * b;
    q.p[1][i] = 128.0 - 0.168736 * r - 0.331264 * g + 0.5 * b;
    q.p[2][i] = 128.0 + 0.5 * r - 0.418688 * g - 0.081312 * b;
  }
  return q;
}

double PlaneSsim(const std::vector<double>& a, const std::vector<double>& b, int w, int h) {
  double sum = 0.0;
  long windows = 0;
  for (int y0 = 0; y0 + kWindow <= h; y0 += kStride) {
    for (int x0 = 0; x0 + kWindow <= w; x0 += kStride) {
      double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
      for (int y = y0; y < y0 + kWindow; ++y) {
        for (int x = x0; x < x0 + kWindow; ++x) {
          const size_t i = static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x);
          sa += a[i];
          sb += b[i];
          saa += a[i] * a[i];
          sbb += b[i] * b[i];
          sab += a[i] * b[i];
        }
      }
      const double n = kWindow * kWindow;
      const double ma = sa / n, mb = sb / n;
      const double va = saa / n - ma * ma, vb = sbb / n - mb * mb, cov = sab / n - ma * mb;
      sum += (2 * ma * mb + kC1) * (2 * cov + kC2) / ((ma * ma + mb * mb + kC1) * (va + vb + kC2));
      ++windows;
    }
  }
  return sum / static_cast<double>(windows);
}

}  // namespace

SsimResult Ssim(const RgbImage& a, const RgbImage& b) {
  if (a.width != b.width || a.height != b.height || a.width < kWindow || a.height < kWindow ||
      a.rgb.size() != b.rgb.size()) {
    std::fprintf(stderr, "Ssim: images of %dx%d and %dx%d\n", a.width, a.height, b.width, b.height);
    std::abort();
  }
  const Planes pa = ToYCbCr(a), pb = ToYCbCr(b);
  SsimResult r;
  r.y = PlaneSsim(pa.p[0], pb.p[0], pa.w, pa.h);
  r.cb = PlaneSsim(pa.p[1], pb.p[1], pa.w, pa.h);
  r.cr = PlaneSsim(pa.p[2], pb.p[2], pa.w, pa.h);
  r.all = (4 * r.y + r.cb + r.cr) / 6;
  return r;
}

}  // namespace nmpc
