// Head-on collisions against the restitution of the clipped linear
// spring-dashpot (Schwager & Poeschel 2007), for explicit and implicit dashpots.

#include <dem/stability.h>
#include <dem/test_scenes.h>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

namespace
{
  /// The worst restitution error over four contact onsets within a step.
  double worst_relative_error(dem::DashpotIntegration integration, double zeta, double steps,
                              bool &never_attractive)
  {
    const double expected = dem::clipped_restitution(zeta);
    double worst = 0;
    for (double phase : {0.0, 0.25, 0.5, 0.75})
      {
        const auto collision = dem::simulate_head_on_collision(integration, zeta, steps, phase);
        worst = std::max(worst, std::abs(collision.restitution / expected - 1));
        never_attractive = never_attractive && collision.never_attractive &&
                           collision.steps_in_contact > 0.1 * steps;
      }
    return worst;
  }
} // namespace

TEST(Restitution, ClosedFormMatchesTheValuesOfThePhysicsNotes)
{
  EXPECT_NEAR(dem::clipped_restitution(0.234), 0.526, 1e-3);
  EXPECT_NEAR(dem::clipped_restitution(2.6), 0.0306, 2e-4);
  EXPECT_NEAR(dem::clipped_restitution(1.0), std::exp(-2.0), 1e-12);
  EXPECT_NEAR(dem::clipped_restitution(1.0 - 1e-9), std::exp(-2.0), 1e-7);
  EXPECT_NEAR(dem::clipped_restitution(1.0 + 1e-9), std::exp(-2.0), 1e-7);
  EXPECT_EQ(dem::clipped_restitution(0.0), 1.0);
  for (double e : {0.03, 0.3, 0.5, 0.9})
    EXPECT_NEAR(dem::clipped_restitution(dem::damping_ratio_for_restitution(e)), e, 1e-12);
}

/// (dashpot integration, zeta, the smallest number of steps per contact time
/// at which the restitution is within 1 %). The implicit update is second
/// order but its error constant is larger for the overdamped pair: 200 steps
/// there, 75 for the explicit one (1.0 % at 50)
/// (docs/dem.md has the table from 3 to 300 steps).
class HeadOnCollision
    : public ::testing::TestWithParam<std::tuple<dem::DashpotIntegration, double, double>>
{
};

TEST_P(HeadOnCollision, RestitutionWithinOnePercent)
{
  const auto [integration, zeta, fewest_steps] = GetParam();
  for (double steps : {fewest_steps, 2 * fewest_steps})
    {
      bool never_attractive = true;
      EXPECT_LT(worst_relative_error(integration, zeta, steps, never_attractive), 0.01)
          << "zeta " << zeta << ", " << steps << " steps per contact";
      EXPECT_TRUE(never_attractive);
    }
}

INSTANTIATE_TEST_SUITE_P(
    SeedsLargestAndSmallestPair, HeadOnCollision,
    ::testing::Values(std::make_tuple(dem::DashpotIntegration::explicit_update, 0.234, 50.0),
                      std::make_tuple(dem::DashpotIntegration::explicit_update, 2.6, 75.0),
                      std::make_tuple(dem::DashpotIntegration::implicit_update, 0.234, 50.0),
                      std::make_tuple(dem::DashpotIntegration::implicit_update, 2.6, 200.0)));

TEST(HeadOnCollision, ImplicitDashpotFollowsTheLawFarBeyondTheExplicitLimit)
{
  // The seed's smallest pair (zeta = 2.61) against the law's closed form at
  // every onset within a step. At 7.5 steps per contact (the presets'
  // resolution, gamma dt / m* = 2.2, beyond the explicit limit 2) within
  // 0.02, the resolution goal; at the seed's dt (3 steps, gamma dt / m* = 5.4)
  // within 0.025 and never attractive: the onset that falls on a sample
  // (phase 0) is 0.023 off there, where the step's midpoint velocity
  // misses the fast decay. The explicit update must be seen to fail.
  const double reduced_mass = 0.5 * 3500 * M_PI / 6 * 1e-15;
  const double zeta = 5e-5 / (2 * std::sqrt(reduced_mass * 100));
  const double seeds_steps = M_PI * std::sqrt(reduced_mass / 100) / 1e-7;
  for (const auto &[steps_per_contact, tolerance] :
       {std::pair{7.5, 0.02}, std::pair{seeds_steps, 0.025}})
    for (int phase = 0; phase < 16; ++phase)
      {
        const auto implicit = dem::simulate_head_on_collision(
            dem::DashpotIntegration::implicit_update, zeta, steps_per_contact, phase / 16.0);
        EXPECT_NEAR(implicit.restitution, dem::clipped_restitution(zeta), tolerance)
            << steps_per_contact << " steps per contact, onset " << phase;
        EXPECT_TRUE(implicit.never_attractive) << "onset " << phase;
      }
  const auto explicit_ =
      dem::simulate_head_on_collision(dem::DashpotIntegration::explicit_update, zeta, seeds_steps);
  EXPECT_TRUE(explicit_.restitution > 1 || !explicit_.never_attractive)
      << "explicit restitution " << explicit_.restitution;
}

namespace
{
  struct ClusterEnergy
  {
    double largest; ///< over the run, relative to the initial energy
    double final;   ///< after 2,000 steps (0.2 ms), relative to the initial energy
    /// The largest total energy (kinetic and springs: no gravity) over the
    /// run, relative to the initial total, mostly the springs' of the 1 %
    /// compression: with dashpots and no work done by the fixed walls it
    /// cannot grow, except by the scheme's own error.
    double largest_total;
  };

  /// The total energy, relative to the initial one, of a cluster of
  /// the seed's smallest particles whose centre sphere touches @p n_neighbors
  /// others (6: simple cubic, 12: FCC), compressed by 1 % of d between six
  /// walls that keep every contact closed, set moving at random, with the
  /// seed's contact law at the seed's dt, without gravity.
  ClusterEnergy cluster_energy(dem::DashpotIntegration integration, int n_neighbors,
                               double time_step = 1e-7, int n_steps = 2000)
  {
    const double d = 10e-6, spacing = 0.99 * d;
    std::vector<dem::Vector> offsets;
    if (n_neighbors == 6)
      for (int axis = 0; axis < 3; ++axis)
        for (double sign : {-1.0, 1.0})
          {
            dem::Vector offset = dem::Vector::Zero();
            offset[axis] = sign * spacing;
            offsets.push_back(offset);
          }
    else
      for (int a = 0; a < 3; ++a)
        for (double s1 : {-1.0, 1.0})
          for (double s2 : {-1.0, 1.0})
            {
              dem::Vector offset = dem::Vector::Zero();
              offset[a] = s1 * spacing / std::sqrt(2.0);
              offset[(a + 1) % 3] = s2 * spacing / std::sqrt(2.0);
              offsets.push_back(offset);
            }
    dem::ParticleSet particles;
    particles.add(dem::Vector::Zero(), 0.5 * d, 3500);
    for (const auto &offset : offsets)
      particles.add(offset, 0.5 * d, 3500);
    std::mt19937_64 random(5);
    std::uniform_real_distribution<double> unit(-1, 1);
    for (auto &v : particles.velocity)
      v = 0.01 * dem::Vector(unit(random), unit(random), unit(random));
    dem::Walls walls;
    const double extent = offsets.front().cwiseAbs().maxCoeff() + 0.49 * d;
    for (int axis = 0; axis < 3; ++axis)
      for (double sign : {-1.0, 1.0})
        {
          dem::Vector normal = dem::Vector::Zero();
          normal[axis] = -sign;
          walls.planes.push_back({-extent * normal, normal});
        }
    dem::SimulationSettings settings;
    settings.time_step = time_step;
    settings.contact.dashpot_integration = integration;
    settings.gravity = dem::Vector::Zero();
    settings.skin = 0.3 * d;
    dem::Simulation simulation(std::move(particles), std::move(walls), settings);
    const double initial = simulation.energy().kinetic();
    const double initial_total = simulation.energy().total();
    double largest = 0, largest_total = 0;
    for (int step = 0; step < n_steps; ++step)
      {
        simulation.step();
        largest = std::max(largest, simulation.energy().kinetic() / initial);
        largest_total = std::max(largest_total, simulation.energy().total() / initial_total);
        if (!simulation.non_finite_state().empty())
          return {INFINITY, INFINITY, INFINITY};
      }
    return {largest, simulation.energy().kinetic() / initial, largest_total};
  }
} // namespace

TEST(PackedCluster, ImplicitDashpotsStayBoundedWithSixOrTwelveContactsAtTheSeedsStep)
{
  // The contacts are damped one after another, each impulse removing kinetic
  // energy, so the dashpots cannot drive a blow-up, as the explicit ones do
  // at the seed's dt. The springs stay explicit: the seed's dt is beyond the
  // 12-contact FCC cluster's normal spring limit (1.04 of it) and both
  // clusters' tangential ones (1.24 and 1.75), and there the total energy,
  // which dashpots and fixed walls can only lower, grows by about a third
  // before the Coulomb cap bounds it. A third of the tangential limit below
  // (2e-8 s) it never grows; below every spring limit of the 12-contact
  // cluster (0.9 of its tangential one, the smallest) it comes to rest.
  // (The 6-contact cluster keeps rolling between its walls, which nothing in
  // this law damps. Its kinetic energy starts near zero and is taken from the
  // springs of the 1 % compression: the bound on the total, kinetic and
  // springs, is the one the law gives, and it bounds the kinetic energy too.)
  constexpr int n_steps = 10000; // 1 ms
  const ClusterEnergy six =
      cluster_energy(dem::DashpotIntegration::implicit_update, 6, 1e-7, n_steps);
  EXPECT_LT(six.largest_total, 2.0);
  const ClusterEnergy twelve =
      cluster_energy(dem::DashpotIntegration::implicit_update, 12, 1e-7, n_steps);
  EXPECT_LT(twelve.largest_total, 2.0);
  double smallest_limit = INFINITY;
  for (const dem::TimeStepLimit &limit :
       dem::time_step_limits(dem::SimulationSettings{}.contact, 10e-6, 3500))
    if (limit.name.find("spring") != std::string::npos &&
        limit.name.find("cluster_6") == std::string::npos)
      smallest_limit = std::min(smallest_limit, limit.value);
  ASSERT_NEAR(smallest_limit, 5.7e-8, 0.1e-8); // the 12-contact cluster's tangential limit
  const ClusterEnergy twelve_below_limit =
      cluster_energy(dem::DashpotIntegration::implicit_update, 12, 0.9 * smallest_limit, n_steps);
  EXPECT_LT(twelve_below_limit.final, 1e-6);
  for (int n_neighbors : {6, 12})
    {
      const ClusterEnergy resolved =
          cluster_energy(dem::DashpotIntegration::implicit_update, n_neighbors, 2e-8, n_steps);
      EXPECT_LT(resolved.largest_total, 1.0 + 1e-3) << n_neighbors << " contacts";
    }

  for (int n_neighbors : {6, 12})
    EXPECT_FALSE(std::isfinite(
        cluster_energy(dem::DashpotIntegration::explicit_update, n_neighbors, 1e-7, n_steps)
            .largest))
        << n_neighbors << " contacts";
}

TEST(RestitutionDamping, EveryPairBouncesWithTheSetRestitution)
{
  // With a fixed gamma (the seed's), a 10 um pair and a 50 um pair bounce
  // differently (zeta differs by 11x); with the restitution model both give
  // the set e, here at 100 steps per contact time of the smaller pair.
  dem::ParticleSet particles;
  for (const double d : {10e-6, 50e-6})
    {
      const double y = d == 10e-6 ? 0.0 : 1e-3;
      particles.add(dem::Vector(-0.5 * d - 1e-7, y, 0), 0.5 * d, 3500);
      particles.add(dem::Vector(0.5 * d + 1e-7, y, 0), 0.5 * d, 3500);
      particles.velocity[particles.size() - 2] = dem::Vector(0.025, 0, 0);
      particles.velocity[particles.size() - 1] = dem::Vector(-0.025, 0, 0);
    }
  const double small_pair_mass = 0.5 * particles.mass[0];
  dem::SimulationSettings settings;
  settings.contact.damping_model = dem::DampingModel::restitution;
  settings.contact.restitution_coefficient = 0.5;
  settings.time_step = M_PI * std::sqrt(small_pair_mass / 100) / 100;
  settings.gravity = dem::Vector::Zero();
  settings.skin = 3e-6;
  dem::Simulation simulation(std::move(particles), dem::Walls{}, settings);
  for (int s = 0; s < 50000; ++s) // the large pair's contact lasts 1,100 steps
    simulation.step();
  const auto &v = simulation.particles().velocity;
  EXPECT_NEAR((v[1].x() - v[0].x()) / 0.05, 0.5, 0.005) << "10 um pair";
  EXPECT_NEAR((v[3].x() - v[2].x()) / 0.05, 0.5, 0.005) << "50 um pair";
}

namespace
{
  /// A chain collision: three 10 um spheres in a line along x, the second
  /// and the third touching at rest, the first coming in at 0.05 m/s with
  /// damping ratio @p zeta (k_n = 100 N/m) at @p steps_per_contact steps per
  /// t_c = pi sqrt(m*/k_n). The spheres are numbered from the left or, with
  /// @p reversed, from the right, which reverses the order of the contacts
  /// in the implicit dashpot pass. Returns the velocities along x after the
  /// collision, from the left.
  std::array<double, 3> chain_collision(dem::DashpotIntegration integration, double zeta,
                                        double steps_per_contact, bool reversed)
  {
    const double r = 5e-6, speed = 0.05, k = 100;
    const double x[3] = {-2 * r - 2e-3 * r, 0, 2 * r};
    dem::ParticleSet particles;
    for (int k_index = 0; k_index < 3; ++k_index)
      particles.add(dem::Vector(x[reversed ? 2 - k_index : k_index], 0, 0), r, 3500);
    particles.velocity[reversed ? 2 : 0] = dem::Vector(speed, 0, 0);
    const double reduced_mass = 0.5 * particles.mass[0];
    dem::SimulationSettings settings;
    settings.time_step = M_PI * std::sqrt(reduced_mass / k) / steps_per_contact;
    settings.contact.normal_damping = 2 * zeta * std::sqrt(reduced_mass * k);
    settings.contact.tangential_damping = settings.contact.normal_damping;
    settings.contact.dashpot_integration = integration;
    settings.gravity = dem::Vector::Zero();
    settings.skin = 0.3 * 2 * r;
    dem::Simulation simulation(std::move(particles), dem::Walls{}, settings);
    for (int step = 0; step < 30 * steps_per_contact; ++step)
      simulation.step();
    std::array<double, 3> result;
    for (int k_index = 0; k_index < 3; ++k_index)
      result[k_index] = simulation.particles().velocity[reversed ? 2 - k_index : k_index].x();
    return result;
  }

  /// The largest difference of the chain's outcome between the two orders,
  /// over the approach speed.
  double order_difference(dem::DashpotIntegration integration, double zeta, double steps)
  {
    const auto forward = chain_collision(integration, zeta, steps, false);
    const auto backward = chain_collision(integration, zeta, steps, true);
    double largest = 0;
    for (int k = 0; k < 3; ++k)
      largest = std::max(largest, std::abs(forward[k] - backward[k]) / 0.05);
    return largest;
  }
} // namespace

TEST(ContactOrder, TheImplicitPassDependsOnTheContactOrderAtFirstOrderInTheStepOnly)
{
  // The dashpot impulses go contact after contact (Gauss-Seidel), so a body
  // with two contacts sees the second one's impulse after the first's. Each
  // impulse is O(z) with z = gamma dt / m*, so the order changes a step by
  // O(z^2) of the relative velocity, a contact of N steps by O(z^2 N) = O(dt):
  // first order in the step, to zero as the step is refined. The explicit
  // dashpots take all forces at once: no dependence at all.
  for (const double zeta : {0.234, 2.6})
    {
      EXPECT_LT(order_difference(dem::DashpotIntegration::explicit_update, zeta, 50), 1e-12);
      const double coarse = order_difference(dem::DashpotIntegration::implicit_update, zeta, 50);
      const double fine = order_difference(dem::DashpotIntegration::implicit_update, zeta, 200);
      // Order 1: a quarter of the step, a quarter of the difference (within 30 %).
      EXPECT_NEAR(coarse / fine, 4.0, 1.2) << "zeta " << zeta << ": " << coarse << ", " << fine;
      EXPECT_LT(fine, 0.01) << "zeta " << zeta;
      // The bound at the cases' 7.5 steps per contact (docs/dem.md): 3 % of
      // the approach speed for the seed's smallest pair (measured 2.6 %),
      // 0.5 % for its largest (0.36 %).
      EXPECT_LT(order_difference(dem::DashpotIntegration::implicit_update, zeta, 7.5),
                zeta > 1 ? 0.03 : 0.005)
          << "zeta " << zeta;
    }
}
