#include "lib/radar/ground_truth.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "absl/strings/strip.h"

namespace radarplace::radar {
namespace {

std::vector<std::string> SplitFields(absl::string_view line) {
  std::vector<std::string> fields;
  for (absl::string_view f : absl::StrSplit(line, ',')) {
    fields.emplace_back(absl::StripAsciiWhitespace(f));
  }
  return fields;
}

absl::Status FieldError(const std::string& path, int line, const std::string& field,
                        const std::string& got, const std::string& expected) {
  return absl::InvalidArgumentError(absl::StrCat(path, ":", line, ": field '", field, "' is '",
                                                 got, "', expected ", expected));
}

absl::Status CheckIncreasing(const std::string& path, int line, int64_t previous,
                             int64_t current) {
  if (current > previous) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat(path, ":", line, ": timestamp ", current,
                   " does not increase (previous row has ", previous, ")"));
}

// Reads all lines; strips a trailing '\r' so files written on Windows parse the same.
absl::StatusOr<std::vector<std::string>> ReadLines(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open ground-truth file"));
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
  }
  if (in.bad()) return absl::DataLossError(absl::StrCat(path, ": read error"));
  return lines;
}

bool IsBlank(const std::string& line) { return absl::StripAsciiWhitespace(line).empty(); }

}  // namespace

double WrapAngle(double radians) {
  if (!std::isfinite(radians)) return radians;
  double wrapped = std::remainder(radians, 2.0 * M_PI);  // [−π, π]
  if (wrapped <= -M_PI) wrapped += 2.0 * M_PI;
  return wrapped;
}

double PlanarDistance(const Pose2D& a, const Pose2D& b) { return std::hypot(a.x - b.x, a.y - b.y); }

absl::StatusOr<std::vector<TimedPose>> ReadOxfordIns(const std::string& path) {
  absl::StatusOr<std::vector<std::string>> lines = ReadLines(path);
  if (!lines.ok()) return lines.status();
  if (lines->empty() || IsBlank(lines->front())) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ":1: expected a header row naming timestamp, northing, easting, yaw"));
  }
  const std::vector<std::string> header = SplitFields(lines->front());
  std::map<std::string, size_t> column;
  for (size_t c = 0; c < header.size(); ++c) column[header[c]] = c;
  const char* const kNeeded[] = {"timestamp", "northing", "easting", "yaw"};
  size_t index[4];
  for (int k = 0; k < 4; ++k) {
    auto it = column.find(kNeeded[k]);
    if (it == column.end()) {
      return absl::InvalidArgumentError(absl::StrCat(path, ":1: header has no '", kNeeded[k],
                                                     "' column (header: '", lines->front(), "')"));
    }
    index[k] = it->second;
  }
  std::vector<TimedPose> track;
  for (size_t n = 1; n < lines->size(); ++n) {
    const std::string& line = (*lines)[n];
    const int line_no = static_cast<int>(n) + 1;
    if (IsBlank(line)) continue;
    const std::vector<std::string> fields = SplitFields(line);
    if (fields.size() != header.size()) {
      return absl::InvalidArgumentError(absl::StrCat(path, ":", line_no, ": has ", fields.size(),
                                                     " fields, expected ", header.size(),
                                                     " (as in the header)"));
    }
    TimedPose sample;
    if (!absl::SimpleAtoi(fields[index[0]], &sample.timestamp_us)) {
      return FieldError(path, line_no, "timestamp", fields[index[0]], "an integer (µs)");
    }
    double* targets[3] = {&sample.pose.x, &sample.pose.y, &sample.pose.yaw};
    for (int k = 1; k < 4; ++k) {
      if (!absl::SimpleAtod(fields[index[k]], targets[k - 1]) || !std::isfinite(*targets[k - 1])) {
        return FieldError(path, line_no, kNeeded[k], fields[index[k]], "a finite number");
      }
    }
    sample.pose.yaw = WrapAngle(sample.pose.yaw);
    if (!track.empty()) {
      if (absl::Status s = CheckIncreasing(path, line_no, track.back().timestamp_us,
                                           sample.timestamp_us);
          !s.ok()) {
        return s;
      }
    }
    track.push_back(sample);
  }
  if (track.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": no INS rows after the header"));
  }
  return track;
}

absl::StatusOr<std::vector<TimedPose>> ReadMulRanGlobalPose(const std::string& path) {
  absl::StatusOr<std::vector<std::string>> lines = ReadLines(path);
  if (!lines.ok()) return lines.status();
  std::vector<TimedPose> track;
  for (size_t n = 0; n < lines->size(); ++n) {
    const std::string& line = (*lines)[n];
    const int line_no = static_cast<int>(n) + 1;
    if (IsBlank(line)) continue;
    const std::vector<std::string> fields = SplitFields(line);
    if (fields.size() != 13) {
      return absl::InvalidArgumentError(
          absl::StrCat(path, ":", line_no, ": has ", fields.size(),
                       " fields, expected 13 (ts_ns, then a 3x4 row-major [R|t])"));
    }
    int64_t ts_ns = 0;
    if (!absl::SimpleAtoi(fields[0], &ts_ns)) {
      return FieldError(path, line_no, "timestamp", fields[0], "an integer (ns)");
    }
    double m[12];
    for (int k = 0; k < 12; ++k) {
      if (!absl::SimpleAtod(fields[k + 1], &m[k]) || !std::isfinite(m[k])) {
        return FieldError(path, line_no, absl::StrCat("column ", k + 2), fields[k + 1],
                          "a finite number");
      }
    }
    TimedPose sample;
    sample.timestamp_us = ts_ns / 1000;
    sample.pose.x = m[3];
    sample.pose.y = m[7];
    sample.pose.yaw = WrapAngle(std::atan2(m[4], m[0]));  // atan2(r21, r11)
    if (!track.empty()) {
      if (absl::Status s = CheckIncreasing(path, line_no, track.back().timestamp_us,
                                           sample.timestamp_us);
          !s.ok()) {
        return s;
      }
    }
    track.push_back(sample);
  }
  if (track.empty()) return absl::InvalidArgumentError(absl::StrCat(path, ": no pose rows"));
  return track;
}

Pose2D InterpolatePose(const std::vector<TimedPose>& track, int64_t timestamp_us) {
  if (track.empty()) return Pose2D{};
  if (timestamp_us <= track.front().timestamp_us) return track.front().pose;
  if (timestamp_us >= track.back().timestamp_us) return track.back().pose;
  // First sample strictly after the time; its predecessor is at or before it.
  auto after = std::upper_bound(
      track.begin(), track.end(), timestamp_us,
      [](int64_t t, const TimedPose& p) { return t < p.timestamp_us; });
  const TimedPose& b = *after;
  const TimedPose& a = *(after - 1);
  const double t = static_cast<double>(timestamp_us - a.timestamp_us) /
                   static_cast<double>(b.timestamp_us - a.timestamp_us);
  Pose2D pose;
  pose.x = a.pose.x + t * (b.pose.x - a.pose.x);
  pose.y = a.pose.y + t * (b.pose.y - a.pose.y);
  // Along the shorter arc: the difference is wrapped before scaling.
  pose.yaw = WrapAngle(a.pose.yaw + t * WrapAngle(b.pose.yaw - a.pose.yaw));
  return pose;
}

}  // namespace radarplace::radar
