// The Oxford Radar RobotCar polar PNG: 8-bit grey, A rows × (11 + B) columns.
// Per row: bytes 0–7 int64 LE timestamp (µs), 8–9 uint16 LE encoder count
// (angle = count / 5600 · 2π), byte 10 valid flag (255 valid), then B power bytes.
// Reading and writing are exact inverses: Write(Read(f)) reproduces f's pixels.
// Thread-safe: the functions share no state.
#pragma once

#include <string>

#include "absl/status/statusor.h"
#include "lib/radar/polar_scan.h"

namespace radarplace::radar {

// Reads an Oxford polar PNG. `timestamp_us` becomes scan.timestamp_us (the foray
// supplies it; pass 0 to take the first azimuth's time). Errors name the file and
// what was expected (size, depth, channels).
absl::StatusOr<PolarScan> ReadOxfordScan(const std::string& path, int64_t timestamp_us = 0);

// The same from a PNG's encoded bytes in memory; `what` names them in errors.
absl::StatusOr<PolarScan> DecodeOxfordPng(const std::string& png_bytes, int64_t timestamp_us,
                                          const std::string& what);

// Decodes an Oxford scan from an already-decoded grey image (rows × cols bytes).
absl::StatusOr<PolarScan> DecodeOxfordRows(const uint8_t* pixels, int rows, int cols,
                                           int64_t timestamp_us, const std::string& what);

// Encoder count for an angle: round(angle / 2π · 5600) mod 5600.
uint16_t EncoderCountForAngle(double angle_rad);
double AngleForEncoderCount(uint16_t count);

// Writes `scan` as an Oxford polar PNG (angles are stored as encoder counts, so they
// round to 2π/5600). Atomic: writes a temporary file and renames it.
absl::Status WriteOxfordScan(const std::string& path, const PolarScan& scan);

}  // namespace radarplace::radar
