#include "lib/common/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

#include "absl/strings/str_format.h"

namespace radarplace {

Progress::Progress(std::string label, int64_t total, std::string unit, double plain_interval_s)
    : label_(std::move(label)),
      total_(total),
      unit_(std::move(unit)),
      plain_interval_s_(plain_interval_s),
      terminal_(isatty(fileno(stderr)) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_ - std::chrono::hours(1)) {}

Progress::~Progress() {
  if (!finished_) Finish();
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

double Progress::rate() const {
  const double t = elapsed_s();
  return t > 0 ? static_cast<double>(done_) / t : 0.0;
}

void Progress::Update(int64_t done, const std::string& status) {
  done_ = done;
  if (!status.empty()) status_ = status;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_draw_).count();
  if (since >= (terminal_ ? 0.2 : plain_interval_s_)) {
    last_draw_ = now;
    Draw(false);
  }
}

void Progress::Finish(const std::string& status) {
  if (finished_) return;
  if (!status.empty()) status_ = status;
  finished_ = true;
  Draw(true);
}

void Progress::Draw(bool final_line) {
  const double r = rate();
  std::string eta = "?";
  if (total_ > 0 && r > 0) eta = FormatDuration(static_cast<double>(total_ - done_) / r);
  std::string line;
  if (terminal_) {
    std::string bar;
    if (total_ > 0) {
      const int width = 24;
      const int filled = static_cast<int>(width * std::min<double>(1.0, double(done_) / total_));
      bar = "[" + std::string(filled, '#') + std::string(width - filled, '.') + "] ";
    }
    line = absl::StrFormat("\r%s %s%lld%s %s  %.1f %s/s  %s %s  %s\033[K", label_, bar,
                           static_cast<long long>(done_),
                           total_ > 0 ? absl::StrFormat("/%lld", static_cast<long long>(total_))
                                      : std::string(),
                           unit_, r, unit_, final_line ? "took" : "ETA",
                           final_line ? FormatDuration(elapsed_s()) : eta, status_);
    if (final_line) line += "\n";
  } else {
    line = absl::StrFormat("%s: %lld%s %s, %.1f %s/s, %s %s%s%s\n", label_,
                           static_cast<long long>(done_),
                           total_ > 0 ? absl::StrFormat("/%lld", static_cast<long long>(total_))
                                      : std::string(),
                           unit_, r, unit_, final_line ? "took" : "ETA",
                           final_line ? FormatDuration(elapsed_s()) : eta,
                           status_.empty() ? "" : ", ", status_);
  }
  std::fputs(line.c_str(), stderr);
  std::fflush(stderr);
}

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  if (seconds < 60) return absl::StrFormat("%.1fs", seconds);
  const int64_t s = static_cast<int64_t>(std::llround(seconds));
  if (s < 3600) return absl::StrFormat("%dm%02ds", s / 60, s % 60);
  return absl::StrFormat("%dh%02dm", s / 3600, (s % 3600) / 60);
}

}  // namespace radarplace
