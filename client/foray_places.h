// A foray folder as a stream of teach places: each scan is read from disk, prepared
// (scan_preparation.h) and paired with its ground-truth pose only when the upload
// asks for it, so memory stays at one scan whatever the foray's length.
//
// Thread-compatible: one upload reads a source at a time.
#pragma once

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "client/radarplace_client.h"
#include "client/scan_preparation.h"
#include "lib/radar/foray.h"

namespace radarplace::client {

class ForayPlaceSource : public TeachPlaceSource {
 public:
  // The foray must have ground truth (a teach run's places need poses). `every`
  // keeps one scan in `every` (1 = all); `limit` > 0 keeps at most that many.
  static absl::StatusOr<std::unique_ptr<ForayPlaceSource>> Open(const std::string& dir,
                                                                const ScanPreparer& preparer,
                                                                size_t every = 1,
                                                                size_t limit = 0);

  size_t size() const override { return count_; }
  absl::Status Read(size_t index, v1::TeachPlace* place) override;
  const radar::Foray& foray() const { return foray_; }
  // Foray index of place `index`.
  size_t ScanIndex(size_t index) const { return index * every_; }

 private:
  ForayPlaceSource(radar::Foray foray, const ScanPreparer& preparer, size_t every, size_t count)
      : foray_(std::move(foray)), preparer_(preparer), every_(every), count_(count) {}

  radar::Foray foray_;
  const ScanPreparer& preparer_;
  size_t every_;
  size_t count_;
};

// Wire pose from a ground-truth pose.
v1::Pose ToWirePose(const radar::Pose2D& pose);

}  // namespace radarplace::client
