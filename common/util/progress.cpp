#include "util/progress.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cmath>

namespace updraft {

ProgressBar::ProgressBar(std::string label)
    : label_(std::move(label)), tty_(isatty(STDERR_FILENO) == 1), start_(std::chrono::steady_clock::now()) {}

void ProgressBar::update(std::size_t done, std::size_t total, const std::string& extra) {
  const auto now = std::chrono::steady_clock::now();
  const double elapsed_s = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed_s > 0 ? static_cast<double>(done) / elapsed_s : 0.0;
  const double eta_s = rate > 0 ? static_cast<double>(total - done) / rate : 0.0;
  const double frac = total ? static_cast<double>(done) / static_cast<double>(total) : 1.0;
  if (tty_) {
    if (done != total && now - last_draw_ < std::chrono::milliseconds(100)) return;
    last_draw_ = now;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(frac * kWidth);
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(kWidth, '.');
    std::fprintf(stderr, "\r%s [%s] %zu/%zu runs  %.1f runs/s  ETA %.0f s %s\x1b[K", label_.c_str(), bar.c_str(), done,
                 total, rate, eta_s, extra.c_str());
    std::fflush(stderr);
  } else {
    const int decile = static_cast<int>(std::floor(frac * 10));
    if (decile == last_decile_) return;
    last_decile_ = decile;
    spdlog::info("{}: {}/{} runs, {:.1f} runs/s, ETA {:.0f} s {}", label_, done, total, rate, eta_s, extra);
  }
}

void ProgressBar::interrupt() {
  if (tty_ && last_draw_ != std::chrono::steady_clock::time_point{}) std::fprintf(stderr, "\n");
}

void ProgressBar::finish() {
  if (tty_) std::fprintf(stderr, "\n");
}

}  // namespace updraft
