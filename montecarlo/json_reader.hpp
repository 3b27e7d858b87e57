// The checked JSON reader every config loader in montecarlo uses: each
// accessor validates type and range and records a ConfigProblem (file, JSON
// pointer, expected, got) instead of throwing, so one pass reports everything.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/scenario.hpp"
#include "core/vehicle.hpp"
#include "montecarlo/config.hpp"

namespace pfmc::detail {

using nlohmann::json;


inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kDeg = kPi / 180.0;

inline std::string show(const json& j) {
  std::string s = j.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

inline std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

/// Bounds of a number, with the words that describe them.
struct Range {
  double lo = -kInf, hi = kInf;
  bool lo_open = false, hi_open = false;
  std::string describe() const {
    std::string s = "a number";
    if (lo > -kInf) s += (lo_open ? " > " : " >= ") + fmt(lo);
    if (hi < kInf) s += std::string(lo > -kInf ? " and" : "") + (hi_open ? " < " : " <= ") + fmt(hi);
    return s;
  }
  bool contains(double v) const {
    if (!std::isfinite(v)) return false;
    if (lo_open ? !(v > lo) : !(v >= lo)) return false;
    if (hi_open ? !(v < hi) : !(v <= hi)) return false;
    return true;
  }
};
inline const Range kAny{};
inline const Range kPositive{0.0, kInf, true, false};
inline const Range kNonNegative{0.0, kInf, false, false};
inline const Range kUnit{0.0, 1.0, false, false};

class Reader {
 public:
  Reader(std::string file, std::vector<ConfigProblem>& out) : file_(std::move(file)), out_(out) {}

  void fail(const std::string& ptr, const std::string& expected, const std::string& got) {
    out_.push_back({file_, ptr, expected, got});
  }

  /// True if j is an object; reports every key not in `allowed`.
  bool object(const json& j, const std::string& ptr, std::initializer_list<const char*> allowed) {
    if (!j.is_object()) {
      fail(ptr, "an object", show(j));
      return false;
    }
    for (auto it = j.begin(); it != j.end(); ++it) {
      bool ok = false;
      for (const char* a : allowed) ok = ok || it.key() == a;
      if (!ok) {
        std::string keys;
        for (const char* a : allowed) keys += std::string(keys.empty() ? "" : ", ") + a;
        fail(ptr + "/" + it.key(), "no unknown keys (allowed here: " + keys + ")", "unknown key \"" + it.key() + "\"");
      }
    }
    return true;
  }

  double number(const json& obj, const char* key, const std::string& ptr, double def, const Range& r = kAny) {
    if (!obj.is_object() || !obj.contains(key)) return def;
    return number_value(obj[key], ptr + "/" + key, r, def);
  }

  double number_value(const json& v, const std::string& ptr, const Range& r, double def) {
    if (!v.is_number()) {
      fail(ptr, r.describe(), show(v));
      return def;
    }
    const double d = v.get<double>();
    if (!r.contains(d)) {
      fail(ptr, r.describe(), show(v));
      return def;
    }
    return d;
  }

  int integer(const json& obj, const char* key, const std::string& ptr, int def, int lo, int hi) {
    if (!obj.is_object() || !obj.contains(key)) return def;
    const json& v = obj[key];
    const std::string p = ptr + "/" + key;
    const std::string want = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!v.is_number_integer() || v.get<long long>() < lo || v.get<long long>() > hi) {
      fail(p, want, show(v));
      return def;
    }
    return v.get<int>();
  }

  bool boolean(const json& obj, const char* key, const std::string& ptr, bool def) {
    if (!obj.is_object() || !obj.contains(key)) return def;
    const json& v = obj[key];
    if (!v.is_boolean()) {
      fail(ptr + "/" + key, "true or false", show(v));
      return def;
    }
    return v.get<bool>();
  }

  /// The value named by obj[key] in `table` (core/scenario.hpp's names), or def when absent.
  template <class E, std::size_t N>
  E named(const json& obj, const char* key, const std::string& ptr, E def, const Named<E> (&table)[N]) {
    if (!obj.is_object() || !obj.contains(key)) return def;
    const json& v = obj[key];
    std::string want = "one of";
    for (const Named<E>& row : table) want += std::string(" \"") + row.name + "\"";
    if (v.is_string()) {
      for (const Named<E>& row : table)
        if (v.get<std::string>() == row.name) return row.value;
    }
    fail(ptr + "/" + key, want, show(v));
    return def;
  }

  std::string choice(const json& obj, const char* key, const std::string& ptr, const std::string& def,
                     std::initializer_list<const char*> options) {
    if (!obj.is_object() || !obj.contains(key)) return def;
    const json& v = obj[key];
    std::string want = "one of";
    for (const char* o : options) want += std::string(" \"") + o + "\"";
    if (v.is_string()) {
      for (const char* o : options)
        if (v.get<std::string>() == o) return o;
    }
    fail(ptr + "/" + key, want, show(v));
    return def;
  }

  std::string string(const json& obj, const char* key, const std::string& ptr, const std::string& def) {
    if (!obj.is_object() || !obj.contains(key)) return def;
    const json& v = obj[key];
    if (!v.is_string()) {
      fail(ptr + "/" + key, "a string", show(v));
      return def;
    }
    return v.get<std::string>();
  }

  /// A fixed-length array of numbers, e.g. [x, y] or [x, y, z].
  bool vec(const json& v, const std::string& ptr, int n, double* out, const Range& r = kAny) {
    if (!v.is_array() || static_cast<int>(v.size()) != n) {
      fail(ptr, "an array of " + std::to_string(n) + " numbers", show(v));
      return false;
    }
    bool ok = true;
    for (int i = 0; i < n; ++i) {
      if (!v[i].is_number() || !r.contains(v[i].get<double>())) {
        fail(ptr + "/" + std::to_string(i), r.describe(), show(v[i]));
        ok = false;
      } else {
        out[i] = v[i].get<double>();
      }
    }
    return ok;
  }

  const std::string& file() const { return file_; }
  std::size_t count() const { return out_.size(); }

 private:
  std::string file_;
  std::vector<ConfigProblem>& out_;
};

}  // namespace pfmc::detail
