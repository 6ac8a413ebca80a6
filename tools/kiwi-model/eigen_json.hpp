// kiwi-model's JSON values for nlohmann-json: Eigen matrices as arrays of
// rows, complex numbers as [re, im], inf and NaN as null; keys stay in the
// order they are added (ordered_json).
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <nlohmann/json.hpp>
#include <vector>

namespace kiwi::tool {

using Json = nlohmann::ordered_json;

inline Json json_number(double value) {
  return std::isfinite(value) ? Json(value) : Json(nullptr);
}

template <typename Derived>
Json json_matrix(const Eigen::MatrixBase<Derived>& m) {
  Json rows = Json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    Json row = Json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      row.push_back(json_number(static_cast<double>(m(i, j))));
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

inline Json json_vector(const std::vector<double>& v) {
  Json out = Json::array();
  for (const double value : v) {
    out.push_back(json_number(value));
  }
  return out;
}

inline Json json_complex_list(const std::vector<std::complex<double>>& v) {
  Json out = Json::array();
  for (const auto& value : v) {
    out.push_back(Json::array({json_number(value.real()), json_number(value.imag())}));
  }
  return out;
}

}  // namespace kiwi::tool
