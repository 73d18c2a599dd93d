#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

namespace dem
{
  using Vector = Eigen::Vector3d;

  /// The particles, one array per attribute (structure of arrays), as the
  /// force and integration loops read them.
  ///
  /// A particle with inverse_mass = inverse_inertia = 0 is held fixed: forces
  /// act on it but do not move it (obstacles in tests).
  struct ParticleSet
  {
    std::vector<Vector> position;
    std::vector<Vector> velocity;
    std::vector<Vector> angular_velocity;
    std::vector<Vector> force;
    std::vector<Vector> torque;
    std::vector<double> radius;
    std::vector<double> mass;
    std::vector<double> inverse_mass;
    std::vector<double> inverse_inertia; ///< 1/I with I = m d^2 / 10 for a solid sphere
    std::vector<std::int32_t> size_class;

    std::size_t size() const { return position.size(); }

    /// Appends a sphere of @p radius and @p density at rest at @p x.
    void add(const Vector &x, double radius, double density, std::int32_t size_class = 0);

    /// Holds particle @p i in place (infinite mass and inertia).
    void freeze(std::size_t i);
  };
} // namespace dem
