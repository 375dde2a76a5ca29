// SPDX-License-Identifier: MIT
// Small order statistics shared by the stages.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace irtrack {

// The upper median (the element of rank n / 2 in ascending order, the
// median for odd n), NaN for no values. Takes a copy: nth_element reorders.
inline double UpperMedian(std::vector<double> values) {
  if (values.empty()) return std::nan("");
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

}  // namespace irtrack
