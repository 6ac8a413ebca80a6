// Minimal JSON output for kiwi-model: numbers with full precision (inf and
// NaN become null), strings, bools, nested arrays of Eigen matrices.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace kiwi::tool {

inline std::string json_number(double value) {
  if (!std::isfinite(value)) {
    return "null";
  }
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

inline std::string json_string(const std::string& value) {
  std::string out = "\"";
  for (const char c : value) {
    if (c == '"' || c == '\\') {
      out += '\\';
    }
    out += c;
  }
  return out + "\"";
}

inline std::string json_bool(bool value) {
  return value ? "true" : "false";
}

template <typename Derived>
std::string json_matrix(const Eigen::MatrixBase<Derived>& m) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    out += i == 0 ? "[" : ",[";
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      // Appended piecewise: GCC 12 -O3 warns falsely (-Wrestrict, bug 105329)
      // about operator+ on a literal and a string.
      if (j != 0) {
        out += ',';
      }
      out += json_number(static_cast<double>(m(i, j)));
    }
    out += "]";
  }
  return out + "]";
}

inline std::string json_vector(const std::vector<double>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i != 0) {
      out += ',';
    }
    out += json_number(v[i]);
  }
  return out + "]";
}

inline std::string json_complex_list(const std::vector<std::complex<double>>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    out += (i == 0 ? "[" : ",[") + json_number(v[i].real()) + "," + json_number(v[i].imag()) + "]";
  }
  return out + "]";
}

// {"key": value, ...} built from already-encoded values, in insertion order.
class JsonObject {
 public:
  JsonObject& add(const std::string& key, const std::string& encoded) {
    text_ += (text_.empty() ? "{" : ",") + json_string(key) + ":" + encoded;
    return *this;
  }
  [[nodiscard]] std::string str() const { return text_.empty() ? "{}" : text_ + "}"; }

 private:
  std::string text_;
};

}  // namespace kiwi::tool
