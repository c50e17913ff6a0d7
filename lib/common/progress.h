// Progress reporting for long jobs (simulate, train, upload, eval).
//
// On a terminal it redraws one line: a bar, done/total, rate, ETA and a free-form
// status (e.g. "loss 3.21"). When stderr is not a terminal (CI, logs) it prints a
// plain line at most every `plain_interval_s` seconds, so logs stay readable.
//
// Thread-compatible: call from one thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace radarplace {

class Progress {
 public:
  // `unit` names what is counted ("scans", "steps"); total 0 means unknown.
  Progress(std::string label, int64_t total, std::string unit, double plain_interval_s = 5.0);
  ~Progress();

  // Sets the absolute count and an optional status text; redraws if due.
  void Update(int64_t done, const std::string& status = "");
  // Prints the final line (always) and ends the bar.
  void Finish(const std::string& status = "");

  double elapsed_s() const;
  double rate() const;  // units per second so far

 private:
  void Draw(bool final_line);

  std::string label_;
  int64_t total_;
  std::string unit_;
  double plain_interval_s_;
  bool terminal_;
  bool finished_ = false;
  int64_t done_ = 0;
  std::string status_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

// "1h02m", "3m07s", "12.3s": compact durations for progress lines and reports.
std::string FormatDuration(double seconds);

}  // namespace radarplace
