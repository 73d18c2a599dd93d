#include <dem/particle_set.h>

#include <cmath>

namespace dem
{
  void ParticleSet::add(const Vector &x, double r, double density, std::int32_t class_index)
  {
    const double m = density * 4.0 / 3.0 * M_PI * r * r * r;
    position.push_back(x);
    velocity.push_back(Vector::Zero());
    angular_velocity.push_back(Vector::Zero());
    force.push_back(Vector::Zero());
    torque.push_back(Vector::Zero());
    radius.push_back(r);
    mass.push_back(m);
    inverse_mass.push_back(1.0 / m);
    inverse_inertia.push_back(1.0 / (0.4 * m * r * r));
    size_class.push_back(class_index);
  }

  void ParticleSet::freeze(std::size_t i)
  {
    inverse_mass[i] = 0;
    inverse_inertia[i] = 0;
    velocity[i].setZero();
    angular_velocity[i].setZero();
  }
} // namespace dem
