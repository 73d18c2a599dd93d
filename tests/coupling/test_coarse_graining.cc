// The coarse-grained fields of docs/coarse_graining.md against what must hold
// exactly or to a stated tolerance: mass, a flat volume fraction in a random
// packing, the shear rate of affine motion, the weight carried by a static
// column, and the width plateau of a homogeneous packing.

#include <coupling/coarse_graining.h>
#include <coupling/coarse_graining_io.h>

#include <dem/simulation.h>

#include <gtest/gtest.h>

#include <array>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <random>

namespace
{
  using coupling::Coordinates;
  using coupling::Grid;
  using coupling::KernelType;
  using Eigen::Vector3d;

  constexpr double d = 1e-3;         // mean diameter [m]
  constexpr double density = 1000.0; // [kg/m^3]

  /// Non-overlapping spheres of diameters in [0.8 d, 1.2 d] dropped at random
  /// into the periodic box [0, side) (random sequential addition: a new
  /// sphere is kept if it overlaps no other or its periodic images), up to
  /// @p n spheres or 200,000 attempts.
  coupling::ParticleSnapshot random_packing(std::size_t n, const Vector3d &side, std::uint64_t seed)
  {
    std::mt19937_64 random(seed);
    std::uniform_real_distribution<double> unit(0, 1);
    coupling::ParticleSnapshot snapshot;
    snapshot.n_classes = 2;
    for (int attempt = 0; attempt < 200000 && snapshot.position.size() < n; ++attempt)
      {
        const double r = 0.5 * d * (0.8 + 0.4 * unit(random));
        const Vector3d x = side.cwiseProduct(Vector3d(unit(random), unit(random), unit(random)));
        bool free = true;
        for (std::size_t j = 0; j < snapshot.position.size() && free; ++j)
          {
            Vector3d offset = x - snapshot.position[j];
            for (int a = 0; a < 3; ++a)
              offset[a] -= side[a] * std::round(offset[a] / side[a]);
            free = offset.norm() >= r + snapshot.radius[j];
          }
        if (!free)
          continue;
        snapshot.position.push_back(x);
        snapshot.velocity.push_back(Vector3d::Zero());
        snapshot.radius.push_back(r);
        snapshot.mass.push_back(density * 4 * M_PI / 3 * r * r * r);
        snapshot.size_class.push_back(r < 0.5 * d ? 0 : 1);
      }
    return snapshot;
  }

  /// A grid of spacing @p h covering [low - margin, high + margin] in
  /// the coordinates @p coordinates picks from 3-D points.
  Grid grid_over(Coordinates coordinates, const Vector3d &low, const Vector3d &high, double h,
                 double margin)
  {
    std::vector<int> axes = coordinates == Coordinates::volume          ? std::vector<int>{0, 1, 2}
                            : coordinates == Coordinates::cross_section ? std::vector<int>{0, 2}
                                                                        : std::vector<int>{1};
    Grid grid;
    grid.coordinates = coordinates;
    grid.spacing = h;
    for (const int a : axes)
      {
        grid.origin.push_back(low[a] - margin);
        grid.n.push_back(static_cast<std::size_t>(std::ceil((high[a] - low[a] + 2 * margin) / h)) +
                         1);
      }
    return grid;
  }

  double total_mass(const coupling::ParticleSnapshot &snapshot)
  {
    double sum = 0;
    for (const double m : snapshot.mass)
      sum += m;
    return sum;
  }

  /// The grid integral (nodes times cell volume) of the density, times the
  /// slab's length for the cross-section.
  double integrated_mass(const coupling::CoarseGrainedFields &fields, double slab_length)
  {
    double sum = 0;
    for (const double rho : fields.density)
      sum += rho;
    return sum * std::pow(fields.grid.spacing, fields.grid.dimension()) * slab_length;
  }

  /// The cross-section's slab is the box's period along y.
  coupling::CoarseGrainingSettings settings_for(KernelType kernel, double width,
                                                const Vector3d &side)
  {
    coupling::CoarseGrainingSettings settings;
    settings.kernel = kernel;
    settings.width = width;
    settings.slab_centre = 0.5 * side.y();
    settings.slab_half_length = 0.5 * side.y();
    return settings;
  }

  // Point sampling on a grid of spacing h = w/4 integrates one Lucy kernel
  // to within 2e-5 (2-D) and 3e-6 (3-D), depending on where the particle
  // sits between nodes (its third derivative jumps at the cutoff); over
  // many particles at random offsets these errors average out as 1/sqrt(N).
  TEST(CoarseGraining, LucyDensityIntegratesToTheMassOnAGridOfQuarterWidth)
  {
    const Vector3d side(12 * d, 12 * d, 12 * d);
    const auto packing = random_packing(1200, side, 1);
    ASSERT_EQ(packing.position.size(), 1200u);
    const double w = d;
    const auto settings = settings_for(KernelType::lucy, w, side);
    for (const auto coordinates : {Coordinates::volume, Coordinates::cross_section})
      {
        const Grid grid = grid_over(coordinates, Vector3d::Zero(), side, w / 4, 2 * w);
        const auto fields = coupling::coarse_grain(packing, grid, settings, false);
        const double slab =
            coordinates == Coordinates::cross_section ? 2 * settings.slab_half_length : 1;
        std::cout << "lucy error " << integrated_mass(fields, slab) / total_mass(packing) - 1
                  << "\n";
        EXPECT_NEAR(integrated_mass(fields, slab) / total_mass(packing), 1.0, 1e-6)
            << "grid dimension " << grid.dimension();
      }
  }

  // The truncated Gaussian jumps by phi(3w) at its cutoff: a node's cell
  // cut by the cutoff sphere misses or adds up to phi(3w) h^dim, and at
  // most the shell of thickness sqrt(dim) h around the sphere is cut, so
  // the relative error per particle is below phi(3w) S(3w) sqrt(dim) h.
  TEST(CoarseGraining, GaussianDensityIntegratesToTheMassWithinItsCutoffJumpBound)
  {
    const Vector3d side(12 * d, 12 * d, 12 * d);
    const auto packing = random_packing(1200, side, 2);
    const double w = 0.5 * d, h = w / 4, c = 3 * w;
    const auto settings = settings_for(KernelType::gaussian, w, side);
    for (const auto coordinates : {Coordinates::volume, Coordinates::cross_section})
      {
        const Grid grid = grid_over(coordinates, Vector3d::Zero(), side, h, c);
        const int dim = grid.dimension();
        const coupling::Kernel<3> kernel3(KernelType::gaussian, w);
        const coupling::Kernel<2> kernel2(KernelType::gaussian, w);
        const double jump = dim == 3 ? kernel3(0.999999 * c) : kernel2(0.999999 * c);
        const double surface = dim == 3 ? 4 * M_PI * c * c : 2 * M_PI * c;
        const double bound = jump * surface * std::sqrt(dim) * h;
        const auto fields = coupling::coarse_grain(packing, grid, settings, false);
        const double slab = dim == 2 ? 2 * settings.slab_half_length : 1;
        const double error = integrated_mass(fields, slab) / total_mass(packing) - 1;
        std::cout << "dim " << dim << " error " << error << " bound " << bound << "\n";
        EXPECT_LT(std::abs(error), bound) << "grid dimension " << dim;
        EXPECT_LT(bound, 0.1); // the bound is tight enough to mean something
      }
  }

  // A random packing is statistically homogeneous: inside, at least one
  // kernel cutoff from the ends of the grid (the packing is periodic, the
  // fields are not), its volume fraction is flat. Averaged over the period
  // along y, the mean matches the packing's solid fraction to 2 %, and no
  // node strays from it by more than the statistical bound below.
  TEST(CoarseGraining, RandomPackingHasAFlatVolumeFractionInside)
  {
    const Vector3d side(16 * d, 16 * d, 16 * d);
    const auto packing = random_packing(100000, side, 3);
    double solid = 0;
    for (std::size_t i = 0; i < packing.position.size(); ++i)
      solid += packing.volume(i);
    const double nu = solid / side.prod();
    EXPECT_GT(nu, 0.25);
    const double w = 1.5 * d, c = 2 * w;
    const auto settings = settings_for(KernelType::lucy, w, side);
    const Grid grid = grid_over(Coordinates::cross_section, Vector3d::Zero(), side, w / 4, 0);
    const auto fields = coupling::coarse_grain(packing, grid, settings, false);
    double sum = 0, largest = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < grid.n[0]; ++i)
      for (std::size_t k = 0; k < grid.n[1]; ++k)
        {
          const double x = grid.origin[0] + i * grid.spacing, z = grid.origin[1] + k * grid.spacing;
          if (x < c || x > side.x() - c || z < c || z > side.z() - c)
            continue;
          const double value = fields.volume_fraction[i * grid.n[1] + k];
          sum += value;
          largest = std::max(largest, std::abs(value / nu - 1));
          ++count;
        }
    ASSERT_GT(count, 500u);
    std::cout << "nu " << nu << " interior mean " << sum / count << " largest deviation " << largest
              << " (" << packing.position.size() << " particles)\n";
    EXPECT_NEAR(sum / count / nu, 1.0, 0.02);
    EXPECT_LT(largest, 0.10);
  }
  // The velocity gradient is a kernel-weighted least-squares fit of an affine
  // field to the particles' velocities, so affine motion returns its
  // gradient exactly (to rounding) wherever the particles span the grid's
  // dimensions, whatever the kernel, the width and the lattice.
  TEST(CoarseGraining, AffineMotionOfALatticeReturnsItsGradientExactly)
  {
    coupling::ParticleSnapshot lattice;
    lattice.n_classes = 1;
    const double shear_rate = 7.0;
    Eigen::Matrix3d gradient;
    gradient << 0.3, -1.1, shear_rate, 0.2, -0.5, 0.4, 0.6, 0.0, 0.2;
    const Vector3d drift(0.01, -0.02, 0.005);
    for (int i = 0; i < 10; ++i)
      for (int j = 0; j < 10; ++j)
        for (int k = 0; k < 10; ++k)
          {
            const Vector3d x = d * Vector3d(i + 0.5, j + 0.5, k + 0.5);
            lattice.position.push_back(x);
            lattice.velocity.push_back(drift + gradient * x);
            lattice.radius.push_back(0.5 * d);
            lattice.mass.push_back(density * M_PI / 6 * d * d * d);
            lattice.size_class.push_back(0);
          }
    const Vector3d side(10 * d, 10 * d, 10 * d);
    for (const auto kernel : {KernelType::lucy, KernelType::gaussian})
      for (const auto coordinates : {Coordinates::volume, Coordinates::cross_section})
        {
          const auto settings = settings_for(kernel, 1.3 * d, side);
          const Grid grid = grid_over(coordinates, Vector3d::Zero(), side, 0.4 * d, 0);
          const auto fields = coupling::coarse_grain(lattice, grid, settings, false);
          // Along y, which the cross-section averages over, the fit sees no
          // variation: its gradient has no y column there.
          Eigen::Matrix3d expected = gradient;
          if (coordinates == Coordinates::cross_section)
            expected.col(1).setZero();
          const Eigen::Matrix3d strain_rate = 0.5 * (expected + expected.transpose());
          double largest = 0;
          for (std::size_t node = 0; node < grid.n_nodes(); ++node)
            {
              const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> found(
                  &fields.velocity_gradient[9 * node]);
              largest = std::max(largest, (found - expected).cwiseAbs().maxCoeff());
              EXPECT_NEAR(fields.shear_rate[node], std::sqrt(2 * strain_rate.squaredNorm()),
                          1e-9 * shear_rate);
            }
          EXPECT_LT(largest, 1e-9 * shear_rate)
              << "grid dimension " << grid.dimension() << ", kernel " << static_cast<int>(kernel);
        }
  }

  /// A column of 1,664 frictionless spheres (diameters 0.9 d to 1.1 d)
  /// settled under gravity in a box of frictionless walls, [0, 10 d]^2
  /// across and open at the top, about 14 d high, with the contacts of its
  /// last step. Without friction
  /// the walls carry none of the weight (no Janssen effect).
  struct SettledColumn
  {
    coupling::ParticleSnapshot snapshot;
    double width = 10 * d;
    double height = 0;                      ///< of the highest particle's top
    double kinetic_energy_per_particle = 0; ///< [J]
    double weight_times_diameter = 0;       ///< m g d of a mean particle [J]
  };

  /// Relaxes @p particles among @p walls, frictionless (so the walls carry
  /// no shear), with damping of restitution about 0.05 and a twentieth of the
  /// contact time of two d-spheres (k_n = 10 N/m) per step, for @p steps
  /// steps, and returns the state of one more step with its contacts.
  coupling::ParticleSnapshot relaxed(dem::ParticleSet particles, dem::Walls walls,
                                     const Vector3d &gravity, int steps)
  {
    dem::SimulationSettings settings;
    settings.gravity = gravity;
    settings.contact.normal_stiffness = 10;
    settings.contact.tangential_stiffness = 8;
    settings.contact.normal_damping = 2.5e-3;
    settings.contact.tangential_damping = 2.5e-3;
    settings.contact.friction_coefficient = 0;
    settings.time_step = 2.5e-5;
    settings.skin = 0.3 * d;
    dem::Simulation simulation(std::move(particles), std::move(walls), settings);
    for (int step = 0; step < steps; ++step)
      simulation.step();
    simulation.record_contact_forces(true);
    simulation.step();
    return coupling::snapshot_of(simulation, 1);
  }

  const SettledColumn &settled_column()
  {
    static const SettledColumn column = [] {
      SettledColumn result;
      std::mt19937_64 random(4);
      std::uniform_real_distribution<double> unit(-1, 1);
      dem::ParticleSet particles;
      const double spacing = 1.12 * d;
      for (int layer = 0; layer < 26; ++layer)
        for (int i = 0; i < 8; ++i)
          for (int j = 0; j < 8; ++j)
            {
              const Vector3d x = Vector3d(0.7 * d + i * spacing, 0.7 * d + j * spacing,
                                          0.6 * d + layer * spacing) +
                                 0.05 * d * Vector3d(unit(random), unit(random), unit(random));
              particles.add(x, 0.5 * d * (1 + 0.1 * unit(random)), density);
            }
      dem::Walls walls;
      for (int a = 0; a < 2; ++a)
        {
          walls.planes.push_back({Vector3d::Zero(), Vector3d::Unit(a)});
          walls.planes.push_back({result.width * Vector3d::Ones(), -Vector3d::Unit(a)});
        }
      walls.planes.push_back({Vector3d::Zero(), Vector3d::UnitZ()});
      result.snapshot =
          relaxed(std::move(particles), std::move(walls), Vector3d(0, 0, -9.81), 14000);
      for (std::size_t i = 0; i < result.snapshot.position.size(); ++i)
        {
          result.height =
              std::max(result.height, result.snapshot.position[i].z() + result.snapshot.radius[i]);
          result.kinetic_energy_per_particle += 0.5 * result.snapshot.mass[i] *
                                                result.snapshot.velocity[i].squaredNorm() /
                                                result.snapshot.position.size();
        }
      result.weight_times_diameter = density * M_PI / 6 * d * d * d * 9.81 * d;
      return result;
    }();
    return column;
  }

  // In static equilibrium the coarse-grained fields balance exactly, d
  // sigma_zz / dz = -rho g, when the contact stress spreads each contact
  // along its branch: across the whole cross-section, the vertical force
  // through a level carries the weight of what is above it, which is the
  // grid integral of rho g above that level. Within 2 % from 3 d above the
  // floor to 3 d below the surface.
  TEST(CoarseGraining, StaticColumnCarriesTheWeightAboveEachLevel)
  {
    const SettledColumn &column = settled_column();
    ASSERT_LT(column.kinetic_energy_per_particle, 1e-3 * column.weight_times_diameter)
        << "the column has not settled";
    const Vector3d side(column.width, column.width, column.height);
    const auto settings = settings_for(KernelType::lucy, d, side);
    const Grid grid = grid_over(Coordinates::cross_section, Vector3d::Zero(), side, d / 4, 2 * d);
    const auto fields = coupling::coarse_grain(column.snapshot, grid, settings);
    const std::size_t nx = grid.n[0], nz = grid.n[1];
    auto across = [&](std::size_t k, auto &&value) {
      double sum = 0;
      for (std::size_t i = 0; i < nx; ++i)
        sum += value(i * nz + k);
      return sum * grid.spacing;
    };
    double weight_above = 0; // per unit length along y [N/m]
    std::size_t checked = 0;
    for (std::size_t k = nz; k-- > 0;)
      {
        const double row_weight =
            9.81 * grid.spacing * across(k, [&](std::size_t node) { return fields.density[node]; });
        weight_above += 0.5 * row_weight; // trapezoid rule from the top down
        const double z = grid.origin[1] + k * grid.spacing;
        if (z > 3 * d && z < column.height - 3 * d)
          {
            const double carried = across(k, [&](std::size_t node) {
              return fields.contact_stress[9 * node + 8] + fields.kinetic_stress[9 * node + 8];
            });
            EXPECT_NEAR(carried / weight_above, 1.0, 0.02) << "at z = " << z / d << " d";
            ++checked;
          }
        weight_above += 0.5 * row_weight;
      }
    EXPECT_GT(checked, 20u);
  }

  // With friction the contact stress is asymmetric, and the order of the
  // dyad l (x) f says which index is the plane's normal: through a
  // horizontal level (normal z), the vertical chains below push those above
  // with their contacts' whole force, so that the level carries, per unit
  // length along y, sigma_zz = F_n and sigma_zx = F_t (the friction) per
  // chain and area, integrated across x, and nothing in sigma_xz or
  // sigma_xx, which no contact's branch has a component of. The count of
  // what crosses the level is the expected value; with each contact spread
  // along its branch it holds for any kernel away from the chains' ends.
  TEST(CoarseGraining, AFrictionalChainsShearLoadIsSigmaZxNotSigmaXz)
  {
    const double d = 10e-6, spacing = d, f_normal = 2e-6, f_tangential = 0.7e-6;
    const int across = 12, along = 4, high = 14;
    coupling::ParticleSnapshot chains;
    chains.n_classes = 1;
    for (int m = 0; m < across; ++m)
      for (int n = 0; n < along; ++n)
        for (int k = 0; k < high; ++k)
          {
            chains.position.emplace_back((m + 0.5) * spacing, (n + 0.5) * spacing, (k + 0.5) * d);
            chains.velocity.push_back(Vector3d::Zero());
            chains.radius.push_back(0.5 * d);
            chains.mass.push_back(3500 * M_PI / 6 * d * d * d);
            chains.size_class.push_back(0);
            if (k > 0) // on this particle from the one below it
              {
                const auto i = static_cast<std::int64_t>(chains.position.size() - 1);
                chains.contacts.push_back({i, i - 1,
                                           chains.position.back() - Vector3d(0, 0, 0.5 * d),
                                           Vector3d(f_tangential, 0, f_normal), Vector3d(0, 0, d)});
              }
          }
    const Vector3d side(across * spacing, along * spacing, high * d);
    const auto settings = settings_for(KernelType::lucy, d, side);
    const Grid grid = grid_over(Coordinates::cross_section, Vector3d::Zero(), side, d / 4, 2 * d);
    const auto fields = coupling::coarse_grain(chains, grid, settings);
    const std::size_t nx = grid.n[0], nz = grid.n[1];
    auto across_x = [&](std::size_t k, int component) {
      double sum = 0;
      for (std::size_t i = 0; i < nx; ++i)
        sum += fields.contact_stress[9 * (i * nz + k) + component];
      return sum * grid.spacing;
    };
    const double per_chain_and_length = across / spacing; // chains across x per unit length in y
    std::size_t checked = 0;
    for (std::size_t k = 0; k < nz; ++k)
      {
        const double z = grid.origin[1] + k * grid.spacing;
        if (z < 3 * d || z > (high - 3) * d)
          continue;
        ++checked;
        // Components a * 3 + b of sigma_ab, a and b in x, y, z; to the
        // grid's quadrature of the kernel (2e-5 for one kernel, see
        // LucyDensityIntegratesToTheMassOnAGridOfQuarterWidth).
        EXPECT_NEAR(across_x(k, 8) / (per_chain_and_length * f_normal), 1.0, 1e-4) << z / d;
        EXPECT_NEAR(across_x(k, 6) / (per_chain_and_length * f_tangential), 1.0, 1e-4) << z / d;
        EXPECT_NEAR(across_x(k, 2), 0.0, 1e-12 * per_chain_and_length * f_normal) << z / d;
        EXPECT_NEAR(across_x(k, 0), 0.0, 1e-12 * per_chain_and_length * f_normal) << z / d;
      }
    EXPECT_GT(checked, 20u);
  }

  /// A homogeneous jammed packing without gravity: 13^3 frictionless
  /// spheres (diameters 0.9 d to 1.1 d) on a jittered lattice 0.917 d apart,
  /// so that they overlap, relaxed with strong damping inside a closed box of
  /// frictionless walls until they are at rest, pressed together at a solid
  /// fraction near 0.67: the same stress everywhere away from the walls.
  const coupling::ParticleSnapshot &jammed_packing()
  {
    static const coupling::ParticleSnapshot packing = [] {
      std::mt19937_64 random(8);
      std::uniform_real_distribution<double> unit(-1, 1);
      dem::ParticleSet particles;
      const double spacing = d / 1.09;
      const double side = 13 * spacing;
      for (int i = 0; i < 13; ++i)
        for (int j = 0; j < 13; ++j)
          for (int k = 0; k < 13; ++k)
            particles.add(spacing * Vector3d(i + 0.5, j + 0.5, k + 0.5) +
                              0.03 * d * Vector3d(unit(random), unit(random), unit(random)),
                          0.5 * d * (1 + 0.1 * unit(random)), density);
      dem::Walls walls;
      for (int a = 0; a < 3; ++a)
        {
          walls.planes.push_back({Vector3d::Zero(), Vector3d::Unit(a)});
          walls.planes.push_back({side * Vector3d::Ones(), -Vector3d::Unit(a)});
        }
      // It comes to rest in about 11,000 steps (rms speed below 2e-4 m/s); at 4,000
      // it still rearranges, at 2e-3 to 7e-3 m/s depending on the rounding.
      return relaxed(std::move(particles), std::move(walls), Vector3d::Zero(), 12000);
    }();
    return packing;
  }

  // The width plateau: in the bulk of a homogeneous jammed packing (the
  // middle 3 d by 3 d of its cross-section, more than a kernel's reach from
  // the walls at either width) with the velocity of a homogeneous shear
  // superposed, the volume fraction changes by less than 2 % and the stress
  // by less than 5 % when w goes from 1 to 2 mean diameters. (The engine has
  // no sheared periodic box: the contact forces are those of the packing at
  // rest.)
  TEST(CoarseGraining, BulkFieldsHaveAPlateauInTheWidth)
  {
    coupling::ParticleSnapshot sheared = jammed_packing();
    // At rest against the shear superposed below (up to 24 mm/s across the box).
    double squared_speeds = 0;
    for (const Vector3d &v : sheared.velocity)
      squared_speeds += v.squaredNorm();
    ASSERT_LT(std::sqrt(squared_speeds / sheared.velocity.size()), 2e-3)
        << "the packing has not come to rest";
    for (std::size_t i = 0; i < sheared.position.size(); ++i)
      sheared.velocity[i] += Vector3d(2.0 * sheared.position[i].z(), 0, 0);
    const double side = 13 * d / 1.09;
    const Vector3d box(side, side, side);
    auto bulk = [&](double w) {
      const auto settings = settings_for(KernelType::lucy, w, box);
      const Grid grid = grid_over(Coordinates::cross_section, Vector3d::Zero(), box, d / 4, 0);
      const auto fields = coupling::coarse_grain(sheared, grid, settings);
      std::array<double, 4> mean{}; // nu, sigma_xx, sigma_zz, p
      int count = 0;
      for (std::size_t i = 0; i < grid.n[0]; ++i)
        for (std::size_t k = 0; k < grid.n[1]; ++k)
          {
            const double x = i * grid.spacing, z = k * grid.spacing;
            if (std::abs(x - 0.5 * side) > 1.5 * d || std::abs(z - 0.5 * side) > 1.5 * d)
              continue;
            const std::size_t node = i * grid.n[1] + k;
            const double *kinetic = &fields.kinetic_stress[9 * node];
            const double *contact = &fields.contact_stress[9 * node];
            mean[0] += fields.volume_fraction[node];
            mean[1] += kinetic[0] + contact[0];
            mean[2] += kinetic[8] + contact[8];
            mean[3] += fields.pressure[node];
            ++count;
          }
      for (double &value : mean)
        value /= count;
      return mean;
    };
    const auto narrow = bulk(d), wide = bulk(2 * d);
    std::cout << "nu " << narrow[0] << " -> " << wide[0] << ", sigma_xx " << narrow[1] << " -> "
              << wide[1] << ", sigma_zz " << narrow[2] << " -> " << wide[2] << ", p " << narrow[3]
              << " -> " << wide[3] << " Pa\n";
    EXPECT_GT(narrow[0], 0.6);
    EXPECT_GT(narrow[3], 0.0);
    EXPECT_NEAR(wide[0] / narrow[0], 1.0, 0.02);
    for (int a = 1; a < 4; ++a)
      EXPECT_NEAR(wide[a] / narrow[a], 1.0, 0.05) << "stress " << a;
  }

  // What the stage writes, the fitting stage reads back: every field of
  // every node, in the grid's own order, bit for bit.
  TEST(CoarseGraining, FieldsRoundTripThroughTheirHdf5File)
  {
    const Vector3d side(6 * d, 6 * d, 6 * d);
    auto packing = random_packing(200, side, 6);
    std::mt19937_64 random(7);
    std::uniform_real_distribution<double> unit(-1, 1);
    for (std::size_t i = 0; i < packing.position.size(); ++i)
      {
        packing.velocity[i] = Vector3d(unit(random), unit(random), unit(random));
        if (i > 0)
          packing.contacts.push_back({static_cast<std::int64_t>(i),
                                      static_cast<std::int64_t>(i - 1), packing.position[i],
                                      Vector3d(unit(random), unit(random), unit(random))});
      }
    const auto settings = settings_for(KernelType::lucy, d, side);
    for (const auto coordinates : {Coordinates::cross_section, Coordinates::volume})
      {
        const Grid grid = grid_over(coordinates, Vector3d::Zero(), side, d / 2, d);
        const auto fields = coupling::coarse_grain(packing, grid, settings);
        const std::filesystem::path file =
            std::filesystem::temp_directory_path() / "drum_test_fields_round_trip.h5";
        {
          base::Hdf5Writer writer(file);
          coupling::write_coarse_grained_fields(writer, "snapshot_0", fields, 1.5, 0.25);
          coupling::write_grid(writer, fields);
          writer.commit();
        }
        const auto read = coupling::read_coarse_grained_fields(file, "snapshot_0");
        std::filesystem::remove(file);
        EXPECT_EQ(read.grid.n, grid.n);
        EXPECT_EQ(read.grid.origin, grid.origin);
        EXPECT_EQ(read.grid.coordinates, coordinates);
        EXPECT_EQ(read.n_classes, fields.n_classes);
        EXPECT_EQ(read.volume_fraction, fields.volume_fraction);
        EXPECT_EQ(read.class_volume_fraction, fields.class_volume_fraction);
        EXPECT_EQ(read.velocity, fields.velocity);
        EXPECT_EQ(read.contact_stress, fields.contact_stress);
        EXPECT_EQ(read.kinetic_stress, fields.kinetic_stress);
        EXPECT_EQ(read.velocity_gradient, fields.velocity_gradient);
        EXPECT_EQ(read.pressure, fields.pressure);
        EXPECT_EQ(read.shear_rate, fields.shear_rate);
        // Stored as u_k = nu_k u_k / nu_k, read back times nu_k.
        ASSERT_EQ(read.class_volume_flux.size(), fields.class_volume_flux.size());
        for (std::size_t a = 0; a < fields.class_volume_flux.size(); ++a)
          EXPECT_NEAR(read.class_volume_flux[a], fields.class_volume_flux[a],
                      1e-15 * std::abs(fields.class_volume_flux[a]));
      }
  }

  // Each class's velocity u_k = sum_{i in k} V_i v_i phi / nu_k is exactly
  // its particles' velocity when the class moves as one, and the
  // volume-averaged velocity is sum_k nu_k u_k / nu: the segregation
  // velocity u_k - u of the kinematic fit comes from these.
  TEST(CoarseGraining, ClassVelocitiesOfClassesMovingApart)
  {
    const Vector3d side(6 * d, 6 * d, 6 * d);
    auto packing = random_packing(200, side, 11);
    const Vector3d small_velocity(0.1, -0.2, 0.3), large_velocity(-0.4, 0.5, 0.05);
    for (std::size_t i = 0; i < packing.position.size(); ++i)
      packing.velocity[i] = packing.size_class[i] == 0 ? small_velocity : large_velocity;
    const auto settings = settings_for(KernelType::lucy, d, side);
    const Grid grid = grid_over(Coordinates::cross_section, Vector3d::Zero(), side, d / 2, d);
    const auto fields = coupling::coarse_grain(packing, grid, settings, false);
    double worst = 0, worst_mean = 0;
    std::size_t checked = 0;
    for (std::size_t node = 0; node < grid.n_nodes(); ++node)
      {
        const double nu_small = fields.class_volume_fraction[2 * node];
        const double nu_large = fields.class_volume_fraction[2 * node + 1];
        if (!(nu_small > 0 && nu_large > 0))
          continue;
        ++checked;
        for (int a = 0; a < 3; ++a)
          {
            worst =
                std::max({worst, std::abs(fields.class_velocity(node, 0, a) - small_velocity[a]),
                          std::abs(fields.class_velocity(node, 1, a) - large_velocity[a])});
            const double mean = (nu_small * small_velocity[a] + nu_large * large_velocity[a]) /
                                (nu_small + nu_large);
            worst_mean =
                std::max(worst_mean, std::abs(fields.volume_averaged_velocity(node, a) - mean));
          }
      }
    std::cout << checked << " nodes with both classes: largest error of u_k " << worst
              << " m/s, of the volume-averaged velocity " << worst_mean << " m/s\n";
    EXPECT_GT(checked, 50u);
    EXPECT_LT(worst, 1e-14);
    EXPECT_LT(worst_mean, 1e-14);
  }
} // namespace
