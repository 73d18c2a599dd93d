#include <dem/atomic_file.h>
#include <dem/drum_run.h>

#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace dem
{
  namespace
  {
    constexpr double gravity = 9.81;

    /// The statistics file: one row per output, rewritten whole (atomically)
    /// each time so that it is never half-written.
    class StatisticsFile
    {
    public:
      explicit StatisticsFile(std::filesystem::path path)
          : path(std::move(path))
      {
        rows << "# step, time [s], phase (0 settling, 1 turning), rotations [1], "
                "kinetic energy [J], particle contacts, wall contacts, sliding share [1], "
                "largest overlap / d_min [1], lost particles, neighbour-list builds, "
                "contacts in solid-body rotation, sliding share there [1]\n";
      }

      void append(const Simulation &simulation, int phase, double rotations, double d_min,
                  double angular_velocity, double drum_radius)
      {
        const ContactStatistics &contacts = simulation.contact_statistics();
        const std::size_t n_contacts = contacts.n_particle_contacts + contacts.n_wall_contacts;
        rows << simulation.step_count() << ", " << std::setprecision(10) << simulation.time()
             << ", " << phase << ", " << rotations << ", " << simulation.energy().kinetic() << ", "
             << contacts.n_particle_contacts << ", " << contacts.n_wall_contacts << ", "
             << (n_contacts ? double(contacts.n_sliding) / n_contacts : 0.0) << ", "
             << contacts.largest_overlap / d_min << ", " << simulation.n_lost_particles() << ", "
             << simulation.n_neighbor_rebuilds() << ", ";
        // Particles that move with the wall within 10 % of its speed: the bed
        // in solid-body rotation (at rest while settling), where a sound
        // contact law keeps contacts from sliding.
        const auto &p = simulation.particles();
        const double tolerance = 0.1 * angular_velocity * drum_radius;
        const auto region = simulation.contacts_where([&](std::size_t i) {
          const Vector wall(angular_velocity * p.position[i].z(), 0,
                            -angular_velocity * p.position[i].x());
          return (p.velocity[i] - (phase == 1 ? wall : Vector::Zero())).norm() < tolerance;
        });
        rows << region.n_contacts << ", "
             << (region.n_contacts ? double(region.n_sliding) / region.n_contacts : 0.0) << '\n';
        write_text_file_atomically(path, [&](std::ostream &out) { out << rows.str(); });
      }

    private:
      std::filesystem::path path;
      std::ostringstream rows;
    };

    /// Empty if the state is sound, else what failed.
    std::string blow_up_of(const Simulation &simulation, double d_min, double maximum_overlap)
    {
      std::ostringstream text;
      const std::string non_finite = simulation.non_finite_state();
      if (!non_finite.empty())
        text << "non-finite state: " << non_finite;
      else if (simulation.n_lost_particles() > 0)
        text << simulation.n_lost_particles() << " particle(s) left the drum, the first particle "
             << simulation.first_lost_particle() << " at ("
             << simulation.particles().position[simulation.first_lost_particle()].transpose()
             << ") m";
      else if (simulation.contact_statistics().largest_overlap > maximum_overlap * d_min)
        text << "overlap of particle " << simulation.contact_statistics().largest_overlap_particle
             << " is " << simulation.contact_statistics().largest_overlap / d_min
             << " d_min, above DEM/Maximum overlap = " << maximum_overlap;
      else
        return "";
      text << ", at t = " << simulation.time() << " s (step " << simulation.step_count() << ")";
      return text.str();
    }
  } // namespace

  DrumRunResult run_drum(const SampleParameters &sample, const DrumParameters &drum,
                         const SimulationParameters &simulation, double output_interval,
                         const std::filesystem::path &output_directory,
                         ProgressReporter::Style progress_style)
  {
    DrumRunResult result;
    const double d_min = sample.minimum_diameter;
    result.classes = discrete_size_classes(sample);
    result.geometry = drum_geometry(sample, drum, result.classes);
    Walls walls = drum_walls(result.geometry, simulation);

    result.limits = time_step_limits(simulation.contact, d_min, simulation.density);
    result.warnings =
        check_time_step(result.limits, simulation.time_step, simulation.allow_unstable_time_step);
    if (result.geometry.length < 10 * sample.size_ratio * d_min)
      result.warnings.push_back(
          "the drum is shorter than 10 d_max: the lateral walls hold the bed");

    std::mt19937_64 random(static_cast<std::uint64_t>(sample.random_seed));
    ParticleSet particles = fill_drum(result.classes, result.geometry, wall_inner_radius(walls),
                                      simulation.density, random);
    result.n_particles = particles.size();

    SimulationSettings settings;
    settings.time_step = simulation.time_step;
    settings.contact = simulation.contact;
    settings.skin = simulation.neighbor_skin * d_min;
    Simulation engine(std::move(particles), std::move(walls), settings);

    const double dt = simulation.time_step;
    const std::int64_t steps_per_output =
        std::max<std::int64_t>(1, std::llround(output_interval / dt));
    const std::int64_t settling_limit = std::llround(drum.maximum_settling_time / dt);
    const std::int64_t rotation_steps = std::llround(drum.rotations * result.geometry.period / dt);
    StatisticsFile statistics(output_directory / "dem_statistics.csv");
    const double settled_energy = drum.settling_energy_fraction * simulation.density * M_PI / 6 *
                                  std::pow(d_min, 3) * gravity * d_min * result.n_particles;

    const auto started = std::chrono::steady_clock::now();
    auto advance = [&](std::int64_t n_steps, int phase, std::int64_t offset) {
      for (std::int64_t s = 0; s < n_steps; ++s)
        engine.step();
      const double rotations =
          phase == 1 ? (engine.step_count() - offset) * dt / result.geometry.period : 0.0;
      statistics.append(engine, phase, rotations, d_min, result.geometry.angular_velocity,
                        0.5 * result.geometry.diameter);
      result.largest_overlap_share = std::max(result.largest_overlap_share,
                                              engine.contact_statistics().largest_overlap / d_min);
      result.blow_up = blow_up_of(engine, d_min, simulation.maximum_overlap);
      return result.blow_up.empty();
    };

    // Settling: the drum at rest until the kinetic energy per particle is
    // below the set fraction of m(d_min) g d_min.
    bool sound = true;
    ProgressReporter settling_progress("DEM settling", settling_limit, "steps", std::cerr,
                                       progress_style);
    while (sound && engine.step_count() < settling_limit)
      {
        sound = advance(std::min(steps_per_output, settling_limit - engine.step_count()), 0, 0);
        settling_progress.update(engine.step_count());
        if (engine.energy().kinetic() < settled_energy)
          {
            result.settled = true;
            break;
          }
      }
    settling_progress.finish();
    result.settling_steps = engine.step_count();
    result.settling_time = engine.time();
    if (!result.settled)
      result.warnings.push_back("the bed did not settle within Drum/Maximum settling time");

    // Turning: the walls move at Omega about the y axis.
    engine.walls().angular_velocity = result.geometry.angular_velocity;
    const std::int64_t start = engine.step_count();
    ProgressReporter turning_progress("DEM turning", rotation_steps, "steps", std::cerr,
                                      progress_style);
    while (sound && engine.step_count() - start < rotation_steps)
      {
        sound = advance(std::min(steps_per_output, rotation_steps - (engine.step_count() - start)),
                        1, start);
        turning_progress.update(engine.step_count() - start);
      }
    turning_progress.finish();

    result.rotation_steps = engine.step_count() - start;
    result.rotations_done = result.rotation_steps * dt / result.geometry.period;
    result.wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    result.particle_steps_per_second =
        result.wall_seconds > 0
            ? engine.step_count() * double(result.n_particles) / result.wall_seconds
            : 0;
    result.neighbor_rebuilds = engine.n_neighbor_rebuilds();
    result.tracked_pairs = engine.n_tracked_pairs();
    result.final_energy = engine.energy();
    result.final_contacts = engine.contact_statistics();
    result.lost_particles = engine.n_lost_particles();
    return result;
  }
} // namespace dem
