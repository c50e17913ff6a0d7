#include "lib/radar/foray.h"

#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <fstream>
#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "lib/radar/mulran_png.h"
#include "lib/radar/oxford_png.h"

namespace radarplace::radar {
namespace {

bool IsDirectory(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}
bool IsFile(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

// Oxford radar.timestamps: one "<ts_us> <chunk>" per line, strictly increasing.
absl::StatusOr<std::vector<int64_t>> ReadOxfordIndex(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open the scan index"));
  std::vector<int64_t> stamps;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    const absl::string_view text = absl::StripAsciiWhitespace(line);
    if (text.empty()) continue;
    std::vector<absl::string_view> fields =
        absl::StrSplit(text, absl::ByAnyChar(" \t"), absl::SkipEmpty());
    int64_t ts = 0;
    int64_t chunk = 0;
    if (fields.size() < 1 || fields.size() > 2 || !absl::SimpleAtoi(fields[0], &ts) ||
        (fields.size() == 2 && !absl::SimpleAtoi(fields[1], &chunk))) {
      return absl::InvalidArgumentError(absl::StrCat(
          path, ":", line_no, ": '", text, "' is not '<timestamp_us> <chunk>' (two integers)"));
    }
    if (!stamps.empty() && ts <= stamps.back()) {
      return absl::InvalidArgumentError(absl::StrCat(path, ":", line_no, ": timestamp ", ts,
                                                     " does not increase (previous line has ",
                                                     stamps.back(), ")"));
    }
    stamps.push_back(ts);
  }
  if (in.bad()) return absl::DataLossError(absl::StrCat(path, ": read error"));
  return stamps;
}

// MulRan: every "<ts_ns>.png" in the polar folder, sorted by time.
absl::StatusOr<std::vector<std::pair<int64_t, std::string>>> ListMulRanScans(
    const std::string& polar_dir) {
  DIR* d = ::opendir(polar_dir.c_str());
  if (d == nullptr) return absl::NotFoundError(absl::StrCat(polar_dir, ": cannot list folder"));
  std::vector<std::pair<int64_t, std::string>> scans;
  absl::Status error;
  while (const dirent* entry = ::readdir(d)) {
    const std::string name = entry->d_name;
    if (!absl::EndsWith(name, ".png")) continue;
    int64_t ts_ns = 0;
    if (!absl::SimpleAtoi(absl::string_view(name).substr(0, name.size() - 4), &ts_ns)) {
      error = absl::InvalidArgumentError(absl::StrCat(
          polar_dir, "/", name, ": file name is not '<timestamp_ns>.png'"));
      break;
    }
    scans.emplace_back(ts_ns, name);
  }
  ::closedir(d);
  if (!error.ok()) return error;
  std::sort(scans.begin(), scans.end());
  for (size_t k = 1; k < scans.size(); ++k) {
    if (scans[k].first / 1000 == scans[k - 1].first / 1000) {
      return absl::InvalidArgumentError(absl::StrCat(
          polar_dir, ": scans ", scans[k - 1].second, " and ", scans[k].second,
          " fall in the same microsecond; timestamps must strictly increase"));
    }
  }
  return scans;
}

absl::Status AttachGroundTruth(const std::string& path, bool oxford,
                               const std::vector<int64_t>& stamps, std::vector<Pose2D>* poses) {
  absl::StatusOr<std::vector<TimedPose>> track =
      oxford ? ReadOxfordIns(path) : ReadMulRanGlobalPose(path);
  if (!track.ok()) return track.status();
  poses->reserve(stamps.size());
  for (int64_t ts : stamps) poses->push_back(InterpolatePose(*track, ts));
  return absl::OkStatus();
}

}  // namespace

const char* ForayFormatName(ForayFormat format) {
  switch (format) {
    case ForayFormat::kOxford:
      return "oxford";
    case ForayFormat::kMulRan:
      return "mulran";
  }
  return "unknown";
}

absl::StatusOr<Foray> Foray::Open(const std::string& dir_in) {
  std::string dir = dir_in;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  if (!IsDirectory(dir)) {
    return absl::NotFoundError(absl::StrCat(dir_in, ": no such foray directory"));
  }
  Foray foray;
  foray.dir_ = dir;
  if (IsFile(dir + "/radar.timestamps")) {
    foray.format_ = ForayFormat::kOxford;
    const std::string index = dir + "/radar.timestamps";
    absl::StatusOr<std::vector<int64_t>> stamps = ReadOxfordIndex(index);
    if (!stamps.ok()) return stamps.status();
    if (stamps->empty()) {
      return absl::InvalidArgumentError(absl::StrCat(index, ": empty foray (no scans listed)"));
    }
    foray.timestamps_us_ = std::move(*stamps);
    foray.files_.reserve(foray.timestamps_us_.size());
    for (size_t k = 0; k < foray.timestamps_us_.size(); ++k) {
      std::string rel = absl::StrCat("radar/", foray.timestamps_us_[k], ".png");
      if (!IsFile(dir + "/" + rel)) {
        return absl::NotFoundError(absl::StrCat(dir, "/", rel, ": missing scan (listed in ",
                                                index, " as entry ", k + 1, ")"));
      }
      foray.files_.push_back(std::move(rel));
    }
    const std::string ins = dir + "/gps/ins.csv";
    if (IsFile(ins)) {
      if (absl::Status s = AttachGroundTruth(ins, true, foray.timestamps_us_, &foray.poses_);
          !s.ok()) {
        return s;
      }
    }
    return foray;
  }
  // MulRan: the sequence root, its sensor_data folder, or sensor_data/radar.
  const std::pair<const char*, const char*> kMulRanLayouts[] = {
      {"/sensor_data/radar/polar", ""}, {"/radar/polar", "/.."}, {"/polar", "/../.."}};
  for (const auto& [polar, to_root] : kMulRanLayouts) {
    const std::string polar_dir = dir + polar;
    if (!IsDirectory(polar_dir)) continue;
    foray.format_ = ForayFormat::kMulRan;
    absl::StatusOr<std::vector<std::pair<int64_t, std::string>>> scans =
        ListMulRanScans(polar_dir);
    if (!scans.ok()) return scans.status();
    if (scans->empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(polar_dir, ": empty foray (no <timestamp_ns>.png scans)"));
    }
    for (const auto& [ts_ns, name] : *scans) {
      foray.timestamps_us_.push_back(ts_ns / 1000);
      foray.files_.push_back(absl::StrCat(polar + 1, "/", name));
    }
    const std::string pose = dir + to_root + "/global_pose.csv";
    if (IsFile(pose)) {
      if (absl::Status s = AttachGroundTruth(pose, false, foray.timestamps_us_, &foray.poses_);
          !s.ok()) {
        return s;
      }
    }
    return foray;
  }
  return absl::InvalidArgumentError(absl::StrCat(
      dir, ": not a recognised foray: expected radar.timestamps + radar/*.png (Oxford) or "
           "sensor_data/radar/polar/*.png (MulRan)"));
}

double Foray::range_resolution_m() const {
  return format_ == ForayFormat::kOxford ? kOxfordRangeResolutionM : kMulRanRangeResolutionM;
}

double Foray::duration_s() const {
  if (timestamps_us_.size() < 2) return 0.0;
  return (timestamps_us_.back() - timestamps_us_.front()) * 1e-6;
}

double Foray::distance_driven_m() const {
  double total = 0.0;
  for (size_t k = 1; k < poses_.size(); ++k) total += PlanarDistance(poses_[k - 1], poses_[k]);
  return total;
}

std::string Foray::scan_path(size_t index) const { return dir_ + "/" + files_.at(index); }

absl::StatusOr<PolarScan> Foray::ReadScan(size_t index) const {
  if (index >= files_.size()) {
    return absl::OutOfRangeError(absl::StrCat(dir_, ": scan index ", index, " out of range (",
                                              files_.size(), " scans)"));
  }
  const std::string path = scan_path(index);
  return format_ == ForayFormat::kOxford ? ReadOxfordScan(path, timestamps_us_[index])
                                         : ReadMulRanScan(path, timestamps_us_[index]);
}

}  // namespace radarplace::radar
