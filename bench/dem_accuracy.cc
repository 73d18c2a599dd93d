// The accuracy that a number of steps per contact buys, against theory:
// restitution of head-on collisions against the clipped spring-dashpot's
// closed form (dem::clipped_restitution), and energy conservation of a
// frictionless, undamped box of spheres.
//
// usage: dem_accuracy OUTPUT_DIR
// writes OUTPUT_DIR/restitution.csv and OUTPUT_DIR/energy.csv; plot them with
// bench/plot_dem_accuracy.py.

#include <dem/atomic_file.h>
#include <dem/test_scenes.h>

#include <cmath>
#include <iostream>

int main(int argc, char **argv)
{
  if (argc != 2)
    {
      std::cerr << "usage: dem_accuracy OUTPUT_DIR\n";
      return 2;
    }
  const std::filesystem::path output(argv[1]);
  std::filesystem::create_directories(output);

  dem::write_text_file_atomically(output / "restitution.csv", [](std::ostream &out) {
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
  });

  dem::write_text_file_atomically(output / "energy.csv", [](std::ostream &out) {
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
  });
  std::cout << "wrote " << (output / "restitution.csv").string() << " and "
            << (output / "energy.csv").string() << '\n';
}
