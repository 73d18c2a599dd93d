// The accuracy that a number of steps per contact buys, against theory:
// restitution of head-on collisions against the clipped spring-dashpot's
// closed form (dem::clipped_restitution), oblique impacts of pairs and on a
// wall against a fine-step integration of the law, and energy conservation of
// a frictionless, undamped box of spheres.
//
// usage: dem_accuracy OUTPUT_DIR
// writes OUTPUT_DIR/restitution.csv, OUTPUT_DIR/impacts.csv,
// OUTPUT_DIR/resolution.csv, OUTPUT_DIR/time_steps.csv and
// OUTPUT_DIR/energy.csv; plot the first and the last with
// bench/plot_dem_accuracy.py.

#include <base/atomic_file.h>
#include <dem/test_scenes.h>
#include <tests/support/impact_reference.h>

#include <algorithm>
#include <array>

#include <cmath>
#include <iostream>

namespace
{
  /// Head-on restitution against the clipped spring-dashpot's closed form,
  /// per dashpot mode, damping ratio and steps per contact, over 8 onsets.
  void write_restitution(std::ostream &out)
  {
    out << "# dashpot, zeta, steps per contact, exact restitution, smallest, largest (over 8 "
           "contact onsets within a step), largest relative error\n";
    for (auto integration :
         {dem::DashpotIntegration::explicit_update, dem::DashpotIntegration::implicit_update})
      for (double zeta : {0.234, 2.6})
        for (double steps : {3.0, 5.0, 10.0, 30.0, 50.0, 100.0, 300.0})
          {
            const double exact = dem::clipped_restitution(zeta);
            double smallest = INFINITY, largest = -INFINITY;
            for (int phase = 0; phase < 8; ++phase)
              {
                const double e =
                    dem::simulate_head_on_collision(integration, zeta, steps, phase / 8.0)
                        .restitution;
                smallest = std::min(smallest, e);
                largest = std::max(largest, e);
              }
            out << (integration == dem::DashpotIntegration::explicit_update ? "explicit"
                                                                            : "implicit")
                << ", " << zeta << ", " << steps << ", " << exact << ", " << smallest << ", "
                << largest << ", "
                << std::max(std::abs(smallest / exact - 1), std::abs(largest / exact - 1)) << '\n';
          }
  }

  /// Oblique impacts of pairs and on a wall against a fine-step
  /// integration of the law (e_n, e_t, spin), over 8 onsets.
  void write_impacts(std::ostream &out)
  {
    out << "# dashpot, pair, zeta, angle [deg], steps per contact, reference e_n, e_t, spin, "
           "then over 8 contact onsets within a step: smallest e_n, largest e_n, smallest e_t, "
           "largest e_t, smallest spin, largest spin, largest |e_n - reference|, largest "
           "|e_t - reference|, largest |spin - reference|\n";
    const std::array<std::pair<const char *, double>, 3> pairs{
        {{"10-10 um", 10e-6}, {"10-50 um", 50e-6}, {"10 um-wall", 0.0}}};
    for (const auto &[pair, second] : pairs)
      for (double zeta : {0.234, 2.6})
        for (double degrees : {15.0, 30.0, 45.0, 60.0})
          {
            dem::Impact impact;
            impact.second_diameter = second;
            impact.damping_ratio = zeta;
            impact.angle = degrees * M_PI / 180;
            const dem::ImpactOutcome exact = reference::reference_impact(impact, 20000);
            for (auto integration : {dem::DashpotIntegration::explicit_update,
                                     dem::DashpotIntegration::implicit_update})
              for (double steps : {25.0, 50.0, 100.0, 200.0, 400.0, 800.0})
                {
                  std::array<double, 3> smallest{INFINITY, INFINITY, INFINITY};
                  std::array<double, 3> largest{-INFINITY, -INFINITY, -INFINITY};
                  std::array<double, 3> deviation{0, 0, 0};
                  const std::array<double, 3> expected{exact.normal_restitution,
                                                       exact.tangential_restitution, exact.spin};
                  for (int phase = 0; phase < 8; ++phase)
                    {
                      impact.steps_per_contact = steps;
                      impact.onset_phase = phase / 8.0;
                      const auto outcome = dem::simulate_impact(integration, impact);
                      const std::array<double, 3> values{
                          outcome.normal_restitution, outcome.tangential_restitution, outcome.spin};
                      for (int k = 0; k < 3; ++k)
                        {
                          smallest[k] = std::min(smallest[k], values[k]);
                          largest[k] = std::max(largest[k], values[k]);
                          deviation[k] = std::max(deviation[k], std::abs(values[k] - expected[k]));
                        }
                    }
                  out << (integration == dem::DashpotIntegration::explicit_update ? "explicit"
                                                                                  : "implicit")
                      << ", " << pair << ", " << zeta << ", " << degrees << ", " << steps;
                  for (double value : expected)
                    out << ", " << value;
                  for (int k = 0; k < 3; ++k)
                    out << ", " << smallest[k] << ", " << largest[k];
                  for (double value : deviation)
                    out << ", " << value;
                  out << '\n';
                }
          }
  }

  /// The seed's law at 3 to 50 steps per contact of each pair (3.0 for the
  /// smallest at the seed's dt, 7.5 in the ci and quick presets): each
  /// pair with its own damping ratio under the seed's constant gamma (2.61 for
  /// 10-10 um, 1.85 for 10-50 um and a 10 um sphere on a wall, 0.234 for
  /// 50-50 um), 16 contact onsets within a step.
  void write_resolution(std::ostream &out)
  {
    out << "# dashpot, pair, zeta, angle [deg], steps per contact, reference e_n, e_t, spin, "
           "then over 16 contact onsets within a step: largest |e_n - reference|, largest "
           "|e_t - reference|, largest |spin - reference|\n";
    for (const dem::SeedPair &pair : dem::seed_pairs())
      for (double degrees : {0.0, 15.0, 30.0, 45.0, 60.0})
        {
          dem::Impact impact = pair.impact_at(degrees);
          const dem::ImpactOutcome exact = reference::reference_impact(impact, 20000);
          const std::array<double, 3> expected{exact.normal_restitution,
                                               exact.tangential_restitution, exact.spin};
          for (auto integration :
               {dem::DashpotIntegration::explicit_update, dem::DashpotIntegration::implicit_update})
            for (double steps : {3.0, 5.0, 7.5, 10.0, 12.5, 15.0, 20.0, 30.0, 50.0})
              {
                std::array<double, 3> deviation{0, 0, 0};
                for (int phase = 0; phase < 16; ++phase)
                  {
                    impact.steps_per_contact = steps;
                    impact.onset_phase = phase / 16.0;
                    const auto outcome = dem::simulate_impact(integration, impact);
                    const std::array<double, 3> values{
                        outcome.normal_restitution,
                        degrees > 0 ? outcome.tangential_restitution : expected[1], outcome.spin};
                    for (int k = 0; k < 3; ++k)
                      deviation[k] = std::max(deviation[k], std::abs(values[k] - expected[k]));
                  }
                out << (integration == dem::DashpotIntegration::explicit_update ? "explicit"
                                                                                : "implicit")
                    << ", " << pair.name << ", " << pair.damping_ratio << ", " << degrees << ", "
                    << steps;
                for (double value : expected)
                  out << ", " << value;
                for (double value : deviation)
                  out << ", " << value;
                out << '\n';
              }
        }
  }

  /// One time step for all of them: dt = t_c(10-10 um) / N, which gives each
  /// pair N sqrt(m* / m*(10-10 um)) steps per contact (10-50 um and a 10 um
  /// sphere on a wall 1.41 N, 50-50 um 11.2 N), the implicit update, every
  /// angle and 16 onsets; per N the largest deviation over all of them.
  void write_time_steps(std::ostream &out)
  {
    out << "# steps per contact of the 10-10 um pair (dt = t_c / N), pair, its steps per "
           "contact, largest |e_n - reference|, largest |e_t - reference|, largest "
           "|spin - reference| over 0-60 deg and 16 onsets (implicit dashpots)\n";
    for (double smallest_steps : {3.0, 5.0, 7.5, 10.0})
      for (const dem::SeedPair &pair : dem::seed_pairs())
        {
          std::array<double, 3> deviation{0, 0, 0};
          for (double degrees : {0.0, 15.0, 30.0, 45.0, 60.0})
            {
              dem::Impact impact = pair.impact_at(degrees);
              const dem::ImpactOutcome exact = reference::reference_impact(impact, 20000);
              const std::array<double, 3> expected{exact.normal_restitution,
                                                   exact.tangential_restitution, exact.spin};
              impact.steps_per_contact = smallest_steps * pair.steps_ratio;
              for (int phase = 0; phase < 16; ++phase)
                {
                  impact.onset_phase = phase / 16.0;
                  const auto outcome =
                      dem::simulate_impact(dem::DashpotIntegration::implicit_update, impact);
                  const std::array<double, 3> values{
                      outcome.normal_restitution,
                      degrees > 0 ? outcome.tangential_restitution : expected[1], outcome.spin};
                  for (int k = 0; k < 3; ++k)
                    deviation[k] = std::max(deviation[k], std::abs(values[k] - expected[k]));
                }
            }
          out << smallest_steps << ", " << pair.name << ", " << smallest_steps * pair.steps_ratio;
          for (double value : deviation)
            out << ", " << value;
          out << '\n';
        }
  }

  /// The energy of a frictionless, undamped box of spheres over time.
  void write_energy(std::ostream &out)
  {
    out << "# steps per contact, step, time [s], relative energy error\n";
    for (double steps : {20.0, 50.0, 100.0})
      {
        dem::Simulation simulation = dem::frictionless_box(3, steps);
        const double initial = simulation.energy().total();
        for (int step = 1; step <= 100000; ++step)
          {
            simulation.step();
            if (step % 500 == 0)
              out << steps << ", " << step << ", " << simulation.time() << ", "
                  << simulation.energy().total() / initial - 1 << '\n';
          }
      }
  }
} // namespace

int main(int argc, char **argv)
{
  if (argc != 2)
    {
      std::cerr << "usage: dem_accuracy OUTPUT_DIR\n";
      return 2;
    }
  const std::filesystem::path output(argv[1]);
  std::filesystem::create_directories(output);

  base::write_text_file_atomically(output / "restitution.csv", write_restitution);
  base::write_text_file_atomically(output / "impacts.csv", write_impacts);
  base::write_text_file_atomically(output / "resolution.csv", write_resolution);
  base::write_text_file_atomically(output / "time_steps.csv", write_time_steps);
  base::write_text_file_atomically(output / "energy.csv", write_energy);
  std::cout << "wrote restitution.csv, impacts.csv, resolution.csv, time_steps.csv and "
               "energy.csv in "
            << output.string() << '\n';
}
