// SPDX-License-Identifier: MIT
// How estimate/'s YAML files write vectors and matrices: a vector as one
// flow sequence, a matrix as a block sequence of flow rows.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>

namespace irtrack::estimate {

inline void EmitSeq(YAML::Emitter& out, const double* values, int n) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < n; ++i) out << values[i];
  out << YAML::EndSeq;
}

template <typename Matrix>
void EmitMatrix(YAML::Emitter& out, const Matrix& m) {
  out << YAML::BeginSeq;
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    const Eigen::Matrix<double, 1, Eigen::Dynamic> row = m.row(i);
    EmitSeq(out, row.data(), static_cast<int>(row.size()));
  }
  out << YAML::EndSeq;
}

}  // namespace irtrack::estimate
