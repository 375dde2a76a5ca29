// SPDX-License-Identifier: MIT
#include "sim/gravity.h"

#include <GeographicLib/NormalGravity.hpp>

#include "core/error.h"

namespace irtrack::sim {

ZonalGravityModel Wgs84Zonals(int max_degree) {
  IRTRACK_CHECK(max_degree >= 0 && max_degree <= 8) << "max_degree " << max_degree;
  const GeographicLib::NormalGravity& normal = GeographicLib::NormalGravity::WGS84();
  ZonalGravityModel model;
  model.mu_m3ps2 = normal.MassConstant();
  model.radius_m = normal.EquatorialRadius();
  model.max_degree = max_degree;
  for (int n = 2; n <= max_degree; n += 2) model.j[n] = normal.DynamicalFormFactor(n);
  return model;
}

Eigen::Vector3d NormalGravitation(const Eigen::Vector3d& r) {
  Eigen::Vector3d g;
  GeographicLib::NormalGravity::WGS84().V0(r.x(), r.y(), r.z(), g.x(), g.y(), g.z());
  return g;
}

}  // namespace irtrack::sim
