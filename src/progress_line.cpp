#include "src/progress_line.hpp"

#include <unistd.h>

#include <cstdio>
#include <memory>

#include <fmt/format.h>

namespace nmpc {

std::string DurationText(double s) {
  const long t = static_cast<long>(s + 0.5);
  return t >= 3600 ? fmt::format("{}h{:02d}m", t / 3600, (t / 60) % 60) : fmt::format("{}m{:02d}s", t / 60, t % 60);
}

RunsProgressFn ProgressLine(const std::string& noun) {
  const bool tty = isatty(fileno(stderr)) != 0;
  auto last_tenth = std::make_shared<int>(-1);
  return [tty, last_tenth, noun](int done, int failed, int total, double elapsed) {
    const double fraction = total > 0 ? static_cast<double>(done) / total : 1.0;
    const std::string eta = done > 0 && done < total ? DurationText(elapsed / done * (total - done)) : std::string("-");
    const std::string text = fmt::format("{}/{} {}, {} failed, {} elapsed, ETA {}", done, total, noun, failed,
                                         DurationText(elapsed), eta);
    if (tty) {
      constexpr int kWidth = 30;
      const int filled = static_cast<int>(fraction * kWidth + 0.5);
      std::fprintf(stderr, "\r  [%s%s] %s   ", std::string(static_cast<size_t>(filled), '#').c_str(),
                   std::string(static_cast<size_t>(kWidth - filled), '.').c_str(), text.c_str());
      if (done == total) std::fputc('\n', stderr);
    } else {
      const int tenth = static_cast<int>(fraction * 10.0);
      if (tenth == *last_tenth) return;
      *last_tenth = tenth;
      std::fprintf(stderr, "  %s\n", text.c_str());
    }
    std::fflush(stderr);
  };
}

}  // namespace nmpc
