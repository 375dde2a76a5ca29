// SPDX-License-Identifier: MIT
// ScalarPart(x): the plain double value of a double or of a ceres::Jet (its
// real part), for branching and table look-ups inside templated models.
// Written without including Ceres: a Jet is anything with a member `a`.
#pragma once

#include <type_traits>

namespace irtrack {

template <typename T>
double ScalarPart(const T& x) {
  if constexpr (std::is_arithmetic_v<T>) {
    return static_cast<double>(x);
  } else {
    return ScalarPart(x.a);
  }
}

}  // namespace irtrack
