// Oblique impacts of spheres on spheres and on a wall: the engine's normal and
// tangential restitution and spin, with explicit and with implicit dashpots,
// against a fine-step integration of the law written apart from the engine's
// code (tests/support/impact_reference.h).

#include <tests/support/impact_reference.h>

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

namespace
{
  using reference::reference_impact;

  std::string describe(const dem::Impact &impact)
  {
    std::ostringstream text;
    text << impact.first_diameter * 1e6 << " um on "
         << (impact.second_diameter == 0 ? std::string("a wall")
                                         : std::to_string(impact.second_diameter * 1e6) + " um")
         << ", zeta " << impact.damping_ratio << ", " << impact.angle * 180 / M_PI
         << " deg, onset phase " << impact.onset_phase << ", " << impact.steps_per_contact
         << " steps per contact";
    return text.str();
  }

  /// (first diameter, second diameter (0: a wall)) of the seed's smallest
  /// pair, an unequal pair and the smallest sphere on a wall.
  class ObliqueImpact : public ::testing::TestWithParam<std::tuple<double, double>>
  {
  };
} // namespace

TEST(ReferenceImpact, ConvergesAndMatchesTheClosedFormRestitution)
{
  // The reference itself, head-on, against the clipped spring-dashpot's
  // closed form; and obliquely, against itself at twice the steps.
  for (double zeta : {0.234, 2.6})
    {
      dem::Impact head_on;
      head_on.damping_ratio = zeta;
      EXPECT_NEAR(reference_impact(head_on, 20000).normal_restitution,
                  dem::clipped_restitution(zeta), 1e-3)
          << "zeta " << zeta;
      dem::Impact oblique = head_on;
      oblique.angle = M_PI / 4;
      const auto coarse = reference_impact(oblique, 20000);
      const auto fine = reference_impact(oblique, 40000);
      EXPECT_NEAR(coarse.tangential_restitution, fine.tangential_restitution, 1e-3);
      EXPECT_NEAR(coarse.spin, fine.spin, 1e-3);
    }
}

TEST_P(ObliqueImpact, BothDashpotIntegrationsFollowTheLawAtEveryAngleAndOnset)
{
  // For the seed's largest pair's damping ratio and its smallest pair's
  // (overdamped), at 15 to 60 degrees and four onsets within a step: e_n, e_t
  // and the spin of the two modes within 0.01 of each other at 200 steps per
  // contact, and within 0.01 of the reference at 800. The scheme is first
  // order where a contact turns from sliding to sticking within a step: at
  // zeta = 2.6 and 30 degrees (tan 30 = 0.58, near mu = 0.5) that step's
  // place shifts the spring's load, up to 0.03 in e_t at 200 steps (0.014
  // at 400, 0.004 at 1,600; docs/dem.md has the table).
  const auto [first, second] = GetParam();
  for (double zeta : {0.234, 2.6})
    for (double degrees : {15.0, 30.0, 45.0, 60.0})
      {
        dem::Impact impact;
        impact.first_diameter = first;
        impact.second_diameter = second;
        impact.damping_ratio = zeta;
        impact.angle = degrees * M_PI / 180;
        const dem::ImpactOutcome reference = reference_impact(impact, 20000);
        for (double phase : {0.0, 0.25, 0.5, 0.75})
          for (const auto &[steps, to_reference] : {std::pair{200.0, 0.03}, std::pair{800.0, 0.01}})
            {
              impact.onset_phase = phase;
              impact.steps_per_contact = steps;
              const auto explicit_ =
                  dem::simulate_impact(dem::DashpotIntegration::explicit_update, impact);
              const auto implicit =
                  dem::simulate_impact(dem::DashpotIntegration::implicit_update, impact);
              for (const auto &[mode, outcome] :
                   {std::pair{"explicit", explicit_}, std::pair{"implicit", implicit}})
                {
                  EXPECT_NEAR(outcome.normal_restitution, reference.normal_restitution,
                              to_reference)
                      << mode << ", " << describe(impact);
                  EXPECT_NEAR(outcome.tangential_restitution, reference.tangential_restitution,
                              to_reference)
                      << mode << ", " << describe(impact);
                  EXPECT_NEAR(outcome.spin, reference.spin, to_reference)
                      << mode << ", " << describe(impact);
                }
              EXPECT_NEAR(explicit_.normal_restitution, implicit.normal_restitution, 0.01)
                  << describe(impact);
              EXPECT_NEAR(explicit_.tangential_restitution, implicit.tangential_restitution, 0.01)
                  << describe(impact);
              EXPECT_NEAR(explicit_.spin, implicit.spin, 0.01) << describe(impact);
            }
      }
}

INSTANTIATE_TEST_SUITE_P(PairsAndWall, ObliqueImpact,
                         ::testing::Values(std::make_tuple(10e-6, 10e-6),
                                           std::make_tuple(10e-6, 50e-6),
                                           std::make_tuple(10e-6, 0.0)));
