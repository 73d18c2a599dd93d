#pragma once

/// Constants every layer shares, written once (the base layer: no deal.II,
/// no particle engine).
namespace base
{
  /// |g| [m/s^2]; gravity points along -z.
  inline constexpr double standard_gravity = 9.81;

  /// The solid fraction of a settled bed of the seed's spheres, which turns
  /// the solid volume into the bulk volume that the filling degree measures,
  /// and the particle density into the bed's bulk density.
  inline constexpr double bulk_solid_fraction = 0.6;
} // namespace base
