#pragma once

// The seed's contact law integrated directly for an impact of two spheres (or
// a sphere on a wall), apart from the engine's code: the reference of the
// impact tests (tests/dem/test_impact.cc) and of bench/dem_accuracy.

#include <dem/test_scenes.h>

#include <cmath>

namespace reference
{
  using dem::Vector;

  /// The seed's law integrated directly with @p steps_per_contact
  /// (symplectic Euler) steps per contact time: the normal force
  /// f_n = max(0, k_n delta - gamma_n u_n), the tangential spring on the
  /// displacement xi accumulated from the contact's onset and kept in the
  /// tangent plane, f_t = -k_t xi - gamma_t u_t capped at mu f_n, and at the
  /// cap xi = -f_t / k_t; u the velocity of the first body's contact point
  /// (at r - delta / 2 from each centre) relative to the second's.
  inline dem::ImpactOutcome reference_impact(const dem::Impact &impact, double steps_per_contact)
  {
    using namespace dem::impact_law;
    const bool on_wall = impact.second_diameter == 0;
    const double r0 = 0.5 * impact.first_diameter, r1 = 0.5 * impact.second_diameter;
    const double m0 = density * M_PI / 6 * std::pow(impact.first_diameter, 3);
    const double m1 = density * M_PI / 6 * std::pow(impact.second_diameter, 3);
    const double inverse_m1 = on_wall ? 0 : 1 / m1;
    const double inverse_i0 = 1 / (0.4 * m0 * r0 * r0);
    const double inverse_i1 = on_wall ? 0 : 1 / (0.4 * m1 * r1 * r1);
    const double reduced_mass = 1 / (1 / m0 + inverse_m1);
    const double gamma = 2 * impact.damping_ratio * std::sqrt(reduced_mass * normal_stiffness);
    const double h = M_PI * std::sqrt(reduced_mass / normal_stiffness) / steps_per_contact;

    const Vector approach = speed * Vector(std::cos(impact.angle), 0, std::sin(impact.angle));
    const double gap = 3 * approach.x() * h;
    // Body 1 (or the wall's surface) at x = 0 on its side facing body 0.
    Vector x0(-r0 - gap, 0, 0), x1(r1, 0, 0);
    Vector v0 = approach / (1 + m0 * inverse_m1), v1 = -m0 * inverse_m1 * v0;
    Vector w0 = Vector::Zero(), w1 = Vector::Zero(), xi = Vector::Zero();
    bool touched = false;
    for (long step = 0; step < 100 * steps_per_contact; ++step)
      {
        const Vector offset = on_wall ? Vector(x0.x(), 0, 0) : Vector(x0 - x1);
        const double distance = offset.norm();
        const double overlap = r0 + (on_wall ? 0 : r1) - distance;
        if (overlap <= 0)
          {
            xi.setZero();
            if (touched && step > 0)
              break;
            x0 += h * v0;
            x1 += h * v1;
            continue;
          }
        touched = true;
        const Vector n = offset / distance;
        const double l0 = r0 - 0.5 * overlap, l1 = r1 - 0.5 * overlap;
        const Vector u = v0 - v1 - (l0 * w0 + l1 * w1).cross(n);
        const double un = u.dot(n);
        const Vector ut = u - un * n;
        const double fn = std::max(0.0, normal_stiffness * overlap - gamma * un);
        const double length = xi.norm();
        xi -= xi.dot(n) * n;
        if (xi.norm() > 0)
          xi *= length / xi.norm();
        xi += h * ut;
        Vector ft = -tangential_stiffness * xi - gamma * ut;
        if (ft.norm() > friction_coefficient * fn)
          {
            ft *= friction_coefficient * fn / ft.norm();
            xi = -ft / tangential_stiffness;
          }
        const Vector force = fn * n + ft;
        const Vector torque_direction = -n.cross(ft);
        v0 += h * force / m0;
        v1 -= h * inverse_m1 * force;
        w0 += h * l0 * inverse_i0 * torque_direction;
        w1 += h * l1 * inverse_i1 * torque_direction;
        x0 += h * v0;
        x1 += h * v1;
      }
    // Measured as the engine's scene measures it: along n = -x and t = z.
    const Vector normal(-1, 0, 0), tangent(0, 0, 1);
    const Vector u = v0 - v1 - (r0 * w0 + r1 * w1).cross(normal);
    const double tangential_before = approach.dot(tangent);
    return {-u.dot(normal) / approach.dot(normal),
            tangential_before != 0 ? -u.dot(tangent) / tangential_before : 0.0,
            w0.norm() * r0 / speed};
  }

} // namespace reference
