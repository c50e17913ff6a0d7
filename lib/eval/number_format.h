// How evaluation outputs spell numbers, shared by the writers (report.cc) and the reader
// (metrics_summary.cc) so that metrics.json's keys and the tables' figures agree.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace radarplace::eval {

// A boundary or count as a key, shortest form: 25 → "25", 12.5 → "12.5".
inline std::string NumberKey(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}
// A precision as its percent key: 0.95 → "95", 0.995 → "99.5".
inline std::string PercentKey(double p) { return NumberKey(std::round(p * 1000) / 10); }

// A fraction as a percentage with two decimals, optionally signed: 0.9512 → "95.12".
inline std::string Percent2(double v, bool sign = false) {
  char buf[32];
  std::snprintf(buf, sizeof buf, sign ? "%+.2f" : "%.2f", 100 * v);
  return buf;
}
// A value with three decimals, optionally signed: 0.5412 → "0.541".
inline std::string Fixed3(double v, bool sign = false) {
  char buf[32];
  std::snprintf(buf, sizeof buf, sign ? "%+.3f" : "%.3f", v);
  return buf;
}

}  // namespace radarplace::eval
