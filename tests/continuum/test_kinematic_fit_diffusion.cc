// The kinematic fit of S against data the advection-segregation-diffusion
// solver made: its steady balance of segregation and diffusion in a sheared
// layer, where every class's flux vanishes, so that the classes' velocities
// relative to the mixture are zero and S shows only in the concentration
// gradients, c_k w_k e = D grad(c_k). The fit must find the solver's S from
// the concentrations alone once it adds back the diffusive velocity
// D grad(c_k) . e / c_k (docs/fit.md); without it, it finds about zero.
// Both from the solver's concentrations on a grid, and from particles placed
// with those concentrations and coarse-grained.

#include "segregation_test_cases.h"

#include <coupling/coarse_graining.h>
#include <coupling/kinematic_fit.h>

#include <deal.II/numerics/fe_field_function.h>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

namespace
{
  using namespace segregation_test;
  using continuum::SegregationClosure;
  using coupling::CoarseGrainedFields;

  constexpr double layer_width = 0.4e-3;                 // of the particles' slab [m]
  constexpr double layer_depth = SteadyLayer::depth;     // [m]
  constexpr double shear_rate = SteadyLayer::shear_rate; // [1/s]
  constexpr double diffusion_coefficient = 0.5;          // A
  constexpr double segregation_length = 1.8e-6;          // S [m]
  const std::vector<double> &diameters = SteadyLayer::diameters;
  const std::array<double, 2> up{{0, 1}}; // e, in (x, z)

  /// The solver's steady state of SteadyLayer with the S and A above.
  std::unique_ptr<continuum::SegregationProblem<2>> steady_layer(bool discontinuity_capturing)
  {
    static const SteadyLayer layer;
    auto problem = layer.make(segregation_length, diffusion_coefficient, discontinuity_capturing);
    problem->run(layer.steady_time, layer.steady_time, {});
    return problem;
  }

  /// c_k of @p problem along z, sampled at @p n points from 0 to the depth.
  std::vector<std::vector<double>> profile(const continuum::SegregationProblem<2> &problem, int n)
  {
    const Vector<double> values(problem.concentrations());
    const Functions::FEFieldFunction<2> c(problem.dofs(), values, problem.mapping_of_the_bed());
    std::vector<std::vector<double>> table;
    Vector<double> at(3);
    for (int i = 0; i < n; ++i)
      {
        c.vector_value(Point<2>(10e-6, layer_depth * i / (n - 1)), at);
        table.push_back({at[0], at[1], at[2]});
      }
    return table;
  }

  /// A cross-section's fields on nodes 5 um apart: nu = 0.6, nu_k = 0.6 c_k
  /// of @p table, every class at rest (the steady state's zero flux),
  /// gammadot uniform.
  CoarseGrainedFields fields_of(const std::vector<std::vector<double>> &table)
  {
    CoarseGrainedFields fields;
    fields.n_classes = 3;
    fields.grid.origin = {0.1e-3, 0};
    fields.grid.spacing = layer_depth / (table.size() - 1);
    fields.grid.n = {5, table.size()};
    const std::size_t nodes = fields.grid.n_nodes();
    fields.volume_fraction.assign(nodes, 0.6);
    fields.shear_rate.assign(nodes, shear_rate);
    fields.class_volume_flux.assign(3 * nodes * 3, 0);
    for (std::size_t node = 0; node < nodes; ++node)
      for (int k = 0; k < 3; ++k)
        fields.class_volume_fraction.push_back(0.6 * table[node % table.size()][k]);
    return fields;
  }

  TEST(KinematicFitWithDiffusion, FindsTheSolversSFromItsSteadyBalance)
  {
    const auto problem = steady_layer(false);
    const auto table = profile(*problem, 201);
    // The balance segregates: the large class holds the top, the small the bottom.
    ASSERT_GT(table.back()[2], 0.6);
    ASSERT_GT(table.front()[0], 0.6);
    const CoarseGrainedFields fields = fields_of(table);
    const double with_diffusion =
        coupling::fit_segregation_length(fields, {}, diameters, SegregationClosure::polydisperse,
                                         up, diffusion_coefficient)
            .slope;
    const double without = coupling::fit_segregation_length(fields, {}, diameters,
                                                            SegregationClosure::polydisperse, up, 0)
                               .slope;
    const auto profile_fit =
        coupling::fit_class_profile(fields, {}, diameters, up, diffusion_coefficient);
    std::cout << "steady balance, S = " << segregation_length << " m: fitted " << with_diffusion
              << " m with the diffusive velocity, " << without
              << " m without; per-class closure's S " << profile_fit.segregation_length.slope
              << " m, sigma_k " << profile_fit.lengths[1].slope << " "
              << profile_fit.lengths[2].slope
              << " (polydisperse: " << segregation_length * std::log(2.0) << " "
              << segregation_length * std::log(3.0) << ")\n";
    // Central differences 5 um apart on a profile whose scale is about
    // 0.1 mm: within 1 %; without the diffusive velocity every measured
    // velocity is zero.
    EXPECT_NEAR(with_diffusion, segregation_length, 0.01 * segregation_length);
    EXPECT_LT(std::abs(without), 1e-3 * segregation_length);
    EXPECT_NEAR(profile_fit.segregation_length.slope, segregation_length,
                0.01 * segregation_length);
    for (int k = 1; k < 3; ++k)
      EXPECT_NEAR(profile_fit.lengths[k].slope, segregation_length * std::log(k + 1.0),
                  0.01 * segregation_length);
  }

  /// With the discontinuity capturing on (every case's setting), the
  /// solver's steady layer has the artificial diffusivity nu <= beta h |b|
  /// beside D, so it segregates as if S were S D / (D + nu): the fit's S is
  /// low by at most nu / D, beta = 0.25, h the cells' diameter, |b| the
  /// largest segregation speed S gammadot ln(d_max / d_min), D its smallest,
  /// A gammadot d_min^2 (7 % here).
  TEST(KinematicFitWithDiffusion, FindsTheSolversSWithinItsArtificialDiffusivity)
  {
    const auto problem = steady_layer(true);
    const CoarseGrainedFields fields = fields_of(profile(*problem, 201));
    const double fitted =
        coupling::fit_segregation_length(fields, {}, diameters, SegregationClosure::polydisperse,
                                         up, diffusion_coefficient)
            .slope;
    const double h = std::sqrt(2.0) * 5e-6;
    const double speed = segregation_length * shear_rate * std::log(3.0);
    const double bound = 0.25 * h * speed / (diffusion_coefficient * shear_rate * 1e-10);
    std::cout << "steady balance with the discontinuity capturing: fitted S / S = "
              << fitted / segregation_length << ", bound 1 - " << bound << "\n";
    EXPECT_LT(fitted, 1.001 * segregation_length);
    EXPECT_GT(fitted, (1 - bound) * segregation_length);
  }

  /// Particles in a slab 0.4 x 0.2 x 1 mm at a solid fraction of 0.6, class k
  /// placed with the density c_k(z) of @p table, velocities Gaussian about
  /// zero (0.05 mm/s): the steady state's zero mean flux.
  coupling::ParticleSnapshot particles_of(const std::vector<std::vector<double>> &table,
                                          std::uint64_t seed)
  {
    constexpr double slab = 0.2e-3;
    std::mt19937_64 random(seed);
    std::uniform_real_distribution<double> uniform(0, 1);
    std::normal_distribution<double> thermal(0, 0.05e-3);
    const auto c_at = [&](int k, double z) {
      const double s = z / layer_depth * (table.size() - 1);
      const std::size_t i = std::min<std::size_t>(s, table.size() - 2);
      return table[i][k] + (s - i) * (table[i + 1][k] - table[i][k]);
    };
    coupling::ParticleSnapshot snapshot;
    snapshot.n_classes = 3;
    for (int k = 0; k < 3; ++k)
      {
        double mean_c = 0, largest_c = 0;
        for (const auto &row : table)
          {
            mean_c += row[k] / table.size();
            largest_c = std::max(largest_c, row[k]);
          }
        const double volume = M_PI / 6 * std::pow(diameters[k], 3);
        const auto count =
            static_cast<std::size_t>(0.6 * mean_c * layer_width * slab * layer_depth / volume);
        for (std::size_t placed = 0; placed < count;)
          {
            const double z = layer_depth * uniform(random);
            if (uniform(random) * largest_c > c_at(k, z))
              continue;
            snapshot.position.emplace_back(layer_width * uniform(random),
                                           slab * (uniform(random) - 0.5), z);
            snapshot.velocity.emplace_back(thermal(random), thermal(random), thermal(random));
            snapshot.radius.push_back(0.5 * diameters[k]);
            snapshot.mass.push_back(2500 * volume);
            snapshot.size_class.push_back(k);
            ++placed;
          }
      }
    return snapshot;
  }

  /// The same layer as particles, coarse-grained (Lucy kernel of width
  /// 30 um, nodes 10 um apart), four independent placements: their mean
  /// fields' S within 10 % of the solver's (the kernel smooths a profile
  /// whose scale is about 0.1 mm; the placements' noise), and the snapshots'
  /// 95 % interval holds it; without the diffusive velocity, about zero.
  TEST(KinematicFitWithDiffusion, FindsTheSolversSFromParticlesPlacedWithItsConcentrations)
  {
    const auto problem = steady_layer(false);
    const auto table = profile(*problem, 1001);
    coupling::Grid grid;
    grid.origin = {0, 0};
    grid.spacing = 10e-6;
    grid.n = {41, 101};
    coupling::CoarseGrainingSettings settings;
    settings.width = 30e-6;
    settings.slab_centre = 0;
    settings.slab_half_length = 0.1e-3;
    std::vector<CoarseGrainedFields> snapshots;
    for (std::uint64_t seed = 1; seed <= 4; ++seed)
      {
        snapshots.push_back(
            coupling::coarse_grain(particles_of(table, seed), grid, settings, false));
        snapshots.back().shear_rate.assign(grid.n_nodes(), shear_rate);
      }
    CoarseGrainedFields average = snapshots[0];
    for (std::size_t a = 0; a < average.class_volume_flux.size(); ++a)
      {
        average.class_volume_flux[a] = 0;
        for (const auto &snapshot : snapshots)
          average.class_volume_flux[a] += snapshot.class_volume_flux[a] / snapshots.size();
      }
    for (std::size_t a = 0; a < average.class_volume_fraction.size(); ++a)
      {
        average.class_volume_fraction[a] = 0;
        for (const auto &snapshot : snapshots)
          average.class_volume_fraction[a] += snapshot.class_volume_fraction[a] / snapshots.size();
      }
    for (std::size_t a = 0; a < average.volume_fraction.size(); ++a)
      {
        average.volume_fraction[a] = 0;
        for (const auto &snapshot : snapshots)
          average.volume_fraction[a] += snapshot.volume_fraction[a] / snapshots.size();
      }
    const auto fit = coupling::fit_segregation_length(
        average, snapshots, diameters, SegregationClosure::polydisperse, up, diffusion_coefficient);
    const double without = coupling::fit_segregation_length(average, {}, diameters,
                                                            SegregationClosure::polydisperse, up, 0)
                               .slope;
    std::cout << "particles placed with the steady profile, S = " << segregation_length
              << " m: fitted " << fit.slope << " m (95 % " << fit.low << " to " << fit.high
              << ") from " << fit.points << " points; without the diffusive velocity " << without
              << " m\n";
    EXPECT_NEAR(fit.slope, segregation_length, 0.10 * segregation_length);
    EXPECT_LT(fit.low, segregation_length);
    EXPECT_GT(fit.high, segregation_length);
    EXPECT_LT(std::abs(without), 0.1 * segregation_length);
  }
} // namespace
