// The reference drum scene of bench/dem_vs_liggghts.py (LIGGGHTS 3.8's
// in.drum with its drum.stl and scene.json) in this engine: turn the drum and
// time it, measure a final state that either code wrote, or fill and settle a
// start state for both.
//
// usage:
//   dem_drum_scene run --scene scene.json --data start.data --spin-steps S --steps T
//                      --threads K --output result.json [--write-data final.data]
//                      [--dashpot implicit|explicit]
//   dem_drum_scene analyse --data final.data
//   dem_drum_scene settle --scene scene.json --output settled.data [--threads K]
//                         [--max-steps M] [--stiffness-scale S]
// Exit status: 0 done, 2 bad input, 1 any other failure.

#include <base/atomic_file.h>
#include <base/input_error.h>
#include <base/progress_reporter.h>
#include <dem/drum_setup.h>
#include <dem/lammps_data.h>
#include <dem/neighbor_search.h>
#include <dem/simulation.h>
#include <dem/stability.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <omp.h>
#include <random>

namespace
{
  namespace fs = std::filesystem;
  using Json = nlohmann::json;

  constexpr const char *usage =
      "usage:\n"
      "  dem_drum_scene run --scene scene.json --data start.data --spin-steps S --steps T\n"
      "                     --threads K --output result.json [--write-data final.data]\n"
      "                     [--dashpot implicit|explicit]\n"
      "  dem_drum_scene analyse --data final.data\n"
      "  dem_drum_scene settle --scene scene.json --output settled.data [--threads K]\n"
      "                        [--max-steps M] [--stiffness-scale S]\n";

  /// The options of a subcommand, `--key value` each.
  class Options
  {
  public:
    /// Throws InputError on a key not in @p required or @p optional, a key
    /// without a value, or a required key that is missing.
    Options(int argc, char **argv, const std::vector<std::string> &required,
            const std::vector<std::string> &optional)
    {
      for (int a = 2; a < argc; a += 2)
        {
          const std::string key = argv[a];
          if (std::find(required.begin(), required.end(), key) == required.end() &&
              std::find(optional.begin(), optional.end(), key) == optional.end())
            throw base::InputError("unknown option '" + key + "' for " + argv[1]);
          if (a + 1 == argc)
            throw base::InputError("option " + key + " needs a value");
          values[key] = argv[a + 1];
        }
      for (const auto &key : required)
        if (!has(key))
          throw base::InputError(std::string(argv[1]) + " needs " + key);
    }

    bool has(const std::string &key) const { return values.count(key) > 0; }
    const std::string &text(const std::string &key) const { return values.at(key); }

    /// The integer value of @p key, at least @p minimum; @p fallback if absent.
    std::int64_t count(const std::string &key, std::int64_t minimum,
                       std::int64_t fallback = 0) const
    {
      if (!has(key))
        return fallback;
      std::size_t used = 0;
      std::int64_t value = 0;
      try
        {
          value = std::stoll(text(key), &used);
        }
      catch (const std::exception &)
        {
        }
      if (used != text(key).size() || value < minimum)
        throw base::InputError(key + " = '" + text(key) +
                               "' is not an integer >= " + std::to_string(minimum));
      return value;
    }

    /// The real value of @p key in [@p minimum, @p maximum]; @p fallback if absent.
    double real(const std::string &key, double minimum, double maximum, double fallback) const
    {
      if (!has(key))
        return fallback;
      std::size_t used = 0;
      double value = NAN;
      try
        {
          value = std::stod(text(key), &used);
        }
      catch (const std::exception &)
        {
        }
      if (used != text(key).size() || !(value >= minimum && value <= maximum))
        throw base::InputError(key + " = '" + text(key) + "' is not a number in [" +
                               std::to_string(minimum) + ", " + std::to_string(maximum) + "]");
      return value;
    }

  private:
    std::map<std::string, std::string> values;
  };

  /// The numbers of scene.json, as dem_vs_liggghts.py writes them.
  struct Scene
  {
    std::int64_t n_particles;
    double size_ratio;
    std::vector<double> diameters; ///< of the size classes [m]
    std::vector<double> number_fractions;
    double drum_radius;          ///< R [m]
    double drum_length;          ///< L_z [m]
    double angular_velocity;     ///< Omega [rad/s], positive about +y
    double period;               ///< [s]
    double time_step;            ///< [s]
    double normal_stiffness;     ///< [N/m]
    double tangential_stiffness; ///< [N/m]
    double normal_damping;       ///< [N s/m]
    double tangential_damping;   ///< [N s/m]
    double friction_coefficient;
    double density;     ///< [kg/m^3]
    double gravity;     ///< [m/s^2], along -z
    fs::path mesh_file; ///< drum.stl beside scene.json

    double minimum_diameter() const
    {
      return *std::min_element(diameters.begin(), diameters.end());
    }
  };

  Scene read_scene(const fs::path &file)
  {
    std::ifstream in(file);
    if (!in)
      throw base::InputError("cannot read scene file " + file.string());
    try
      {
        const Json scene = Json::parse(in);
        return {scene.at("n").get<std::int64_t>(),
                scene.at("alpha").get<double>(),
                scene.at("d_classes").get<std::vector<double>>(),
                scene.at("number_fractions").get<std::vector<double>>(),
                scene.at("drum_radius").get<double>(),
                scene.at("drum_length").get<double>(),
                scene.at("omega").get<double>(),
                scene.at("period").get<double>(),
                scene.at("dt").get<double>(),
                scene.at("kn").get<double>(),
                scene.at("kt").get<double>(),
                scene.at("gamma_n").get<double>(),
                scene.at("gamma_t").get<double>(),
                scene.at("mu").get<double>(),
                scene.at("rho").get<double>(),
                scene.at("g").get<double>(),
                file.parent_path() / "drum.stl"};
      }
    catch (const Json::exception &error)
      {
        throw base::InputError("scene file " + file.string() + ": " + error.what());
      }
  }

  /// The drum of drum.stl, shell and end caps, at rest. LIGGGHTS drops a
  /// particle that leaves its box (|x|, |z| < 1.05 R, |y| < 0.55 L_z); here a
  /// particle is lost when it leaves the cylinder inscribed in that box.
  dem::Walls scene_walls(const Scene &scene)
  {
    dem::Walls walls;
    walls.mesh = dem::TriangleMesh::read_stl(scene.mesh_file);
    walls.mesh->face_the_axis();
    walls.containment_radius = 1.05 * scene.drum_radius;
    walls.containment_half_length = 0.55 * scene.drum_length;
    return walls;
  }

  /// in.drum's contact law: hooke/stiffness with tangential history and
  /// absolute damping, whose dashpot LIGGGHTS evaluates explicitly, and
  /// limitForce on (the Signorini clip, as ours); neighbor 0.3 d_min.
  dem::SimulationSettings scene_settings(const Scene &scene)
  {
    dem::SimulationSettings settings;
    settings.time_step = scene.time_step;
    settings.gravity = dem::Vector(0, 0, -scene.gravity);
    settings.skin = 0.3 * scene.minimum_diameter();
    settings.contact.normal_stiffness = scene.normal_stiffness;
    settings.contact.tangential_stiffness = scene.tangential_stiffness;
    settings.contact.normal_damping = scene.normal_damping;
    settings.contact.tangential_damping = scene.tangential_damping;
    settings.contact.friction_coefficient = scene.friction_coefficient;
    settings.contact.damping_model = dem::DampingModel::absolute;
    settings.contact.dashpot_integration = dem::DashpotIntegration::explicit_update;
    settings.contact.validate();
    return settings;
  }

  /// Refuses a time step beyond the stability limits of one pair, and warns
  /// of the others (the benchmark's scenes accept the packed clusters' limits,
  /// as LIGGGHTS runs them).
  void check_stability(const dem::SimulationSettings &settings, const Scene &scene)
  {
    const auto limits =
        dem::time_step_limits(settings.contact, scene.minimum_diameter(), scene.density);
    for (const auto &warning : dem::check_time_step(limits, settings.time_step, false, true))
      std::cerr << "warning: " << warning << '\n';
  }

  /// What the final states of both codes are compared by, measured from
  /// positions and velocities alone, so the same way for either code.
  struct BedMeasures
  {
    std::size_t n_particles = 0;
    std::size_t n_contacts = 0; ///< particle pairs with an overlap > 0
    double coordination = 0;    ///< 2 n_contacts / n_particles
    double kinetic_energy = 0;  ///< sum of m v^2 / 2 + I w^2 / 2, I = m d^2 / 10 [J]
  };

  BedMeasures measure_bed(const dem::ParticleSet &particles)
  {
    BedMeasures bed;
    bed.n_particles = particles.size();
    // Pairs closer than the sum of their radii.
    bed.n_contacts = dem::find_pairs_within(particles.position, particles.radius, 0.0).size();
    bed.coordination = bed.n_particles ? 2.0 * bed.n_contacts / bed.n_particles : 0.0;
    for (std::size_t i = 0; i < particles.size(); ++i)
      {
        const double m = particles.mass[i];
        const double inertia = 0.4 * m * particles.radius[i] * particles.radius[i];
        bed.kinetic_energy += 0.5 * m * particles.velocity[i].squaredNorm() +
                              0.5 * inertia * particles.angular_velocity[i].squaredNorm();
      }
    return bed;
  }

  Json to_json(const BedMeasures &bed)
  {
    return {{"n", bed.n_particles},
            {"particle_contacts", bed.n_contacts},
            {"coordination", bed.coordination},
            {"kinetic_energy", bed.kinetic_energy}};
  }

  /// Steps between the samples of the mean coordination number, as
  /// dem_vs_liggghts.py has LIGGGHTS' thermo output sample it.
  constexpr std::int64_t coordination_interval = 1000;

  /// Turns the drum from a data file's state: S steps to spin up, then T
  /// timed steps.
  int run(const Options &options)
  {
    const Scene scene = read_scene(options.text("--scene"));
    dem::LammpsData data = dem::read_lammps_data(options.text("--data"));
    const std::int64_t spin_steps = options.count("--spin-steps", 0);
    const std::int64_t timed_steps = options.count("--steps", 1);
    omp_set_num_threads(static_cast<int>(options.count("--threads", 1)));

    dem::SimulationSettings settings = scene_settings(scene);
    // Implicit dashpots for the seed's own damping, which LIGGGHTS' explicit
    // ones cannot take at a usable time step (the time-to-solution measurement).
    if (options.has("--dashpot"))
      {
        if (options.text("--dashpot") != "implicit" && options.text("--dashpot") != "explicit")
          throw base::InputError("--dashpot = '" + options.text("--dashpot") +
                                 "' is neither implicit nor explicit");
        if (options.text("--dashpot") == "implicit")
          settings.contact.dashpot_integration = dem::DashpotIntegration::implicit_update;
      }
    check_stability(settings, scene);
    dem::Walls walls = scene_walls(scene);
    // move/mesh rotate axis 0 1 0 with a positive period turns by the right-hand rule about +y.
    walls.angular_velocity = scene.angular_velocity;
    dem::sort_spatially(data);
    dem::Simulation engine(data.particles, std::move(walls), settings);

    for (std::int64_t s = 0; s < spin_steps; ++s)
      engine.step();
    const std::int64_t rebuilds_before = engine.n_neighbor_rebuilds();
    // The coordination number flickers (static overlaps of 1e-13 m against
    // vibrations of 1e-10 m), so it is also averaged over the timed steps,
    // every coordination_interval as LIGGGHTS' thermo output samples it.
    double coordination_sum = 0;
    std::int64_t n_samples = 0;
    const auto start = std::chrono::steady_clock::now();
    for (std::int64_t s = 1; s <= timed_steps; ++s)
      {
        engine.step();
        if (s % coordination_interval == 0)
          {
            coordination_sum += 2.0 * engine.contact_statistics().n_particle_contacts /
                                double(engine.particles().size());
            ++n_samples;
          }
      }
    const double wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    data.particles = engine.particles();
    const BedMeasures bed = measure_bed(data.particles);
    const dem::ContactStatistics &contacts = engine.contact_statistics();
    const Json result = {
        {"code", "dem"},
        {"n", data.particles.size()},
        {"spin_steps", spin_steps},
        {"steps", timed_steps},
        {"threads", omp_get_max_threads()},
        {"time_step", settings.time_step},
        {"wall_seconds", wall_seconds},
        {"particle_steps_per_second", data.particles.size() * double(timed_steps) / wall_seconds},
        {"lost_particles", engine.n_lost_particles()},
        {"coordination", bed.coordination},
        {"mean_coordination", n_samples ? coordination_sum / n_samples : NAN},
        {"coordination_samples", n_samples},
        {"kinetic_energy", bed.kinetic_energy},
        {"particle_contacts", bed.n_contacts},
        {"neighbor_rebuilds", engine.n_neighbor_rebuilds() - rebuilds_before},
        {"neighbor_rebuilds_total", engine.n_neighbor_rebuilds()},
        // The engine's own view, from the last force evaluation: a check on the measures above.
        {"engine",
         {{"particle_contacts", contacts.n_particle_contacts},
          {"wall_contacts", contacts.n_wall_contacts},
          {"kinetic_energy", engine.energy().kinetic()},
          {"tracked_pairs", engine.n_tracked_pairs()}}}};
    base::write_text_file_atomically(options.text("--output"),
                                     [&](std::ostream &out) { out << result.dump(1) << '\n'; });
    if (options.has("--write-data"))
      {
        data.title = "final state of the reference drum from dem_drum_scene run";
        dem::write_lammps_data(options.text("--write-data"), data);
      }
    std::cout << result.dump() << '\n';
    return 0;
  }

  int analyse(const Options &options)
  {
    const dem::LammpsData data = dem::read_lammps_data(options.text("--data"));
    std::cout << to_json(measure_bed(data.particles)).dump(1) << '\n';
    return 0;
  }

  /// The scene's sizes as this engine builds them (the same rule as the scene
  /// of bench/dem_vs_liggghts.py); InputError if the scene has other ones.
  dem::SampleSizes scene_sample_sizes(const Scene &scene, std::mt19937_64 &random)
  {
    dem::SampleParameters sample;
    sample.n_particles = scene.n_particles;
    sample.size_ratio = scene.size_ratio;
    sample.minimum_diameter = scene.minimum_diameter();
    sample.n_size_classes = static_cast<std::int64_t>(scene.diameters.size());
    sample.validate();
    const dem::SampleSizes sizes = dem::sample_sizes(sample, random);
    const dem::SizeClasses &classes = sizes.classes;
    for (std::size_t k = 0; k < classes.diameter.size(); ++k)
      if (std::abs(classes.diameter[k] / scene.diameters[k] - 1) > 1e-9 ||
          std::abs(classes.number_fraction[k] / scene.number_fractions[k] - 1) > 1e-9)
        throw base::InputError("the scene's size class " + std::to_string(k) +
                               " is not that of dem::discrete_size_classes");
    return sizes;
  }

  /// The settling's contact law and time step. It only makes a start state,
  /// and a bed at rest holds the same overlaps under any dashpot, so it
  /// trades accuracy for speed: one restitution coefficient of 0.1 for every
  /// pair (the scene's absolute dashpot leaves the large particles nearly
  /// undamped), no tangential dashpot (which would hold a small grain sliding
  /// under its weight to microns per second), and 0.8 of the smallest
  /// stability limit as the time step. The dashpots stay explicit: at N =
  /// 2,000 the bed settles in 0.6 of the wall time of implicit ones (whose
  /// bed ends 0.5 % lower in potential energy).
  ///
  /// With @p stiffness_scale < 1 the springs are softer and the step longer
  /// (the limits grow as its inverse square root): at 0.01, ten times fewer
  /// steps. The bed's overlaps are then 1/stiffness_scale times the scene's;
  /// at the scene's stiffness they relax within the run's spin-up steps,
  /// releasing about 0.5 k delta^2, a fraction of m g d_min per contact.
  dem::SimulationSettings settling_settings(const Scene &scene, double stiffness_scale)
  {
    dem::SimulationSettings settings = scene_settings(scene);
    settings.contact.normal_stiffness *= stiffness_scale;
    settings.contact.tangential_stiffness *= stiffness_scale;
    settings.contact.damping_model = dem::DampingModel::restitution;
    settings.contact.restitution_coefficient = 0.1;
    settings.contact.tangential_damping = 0;
    settings.contact.validate();
    double smallest_limit = INFINITY;
    for (const auto &limit :
         dem::time_step_limits(settings.contact, scene.minimum_diameter(), scene.density))
      if (limit.applies)
        smallest_limit = std::min(smallest_limit, limit.value);
    settings.time_step = 0.8 * smallest_limit;
    return settings;
  }

  /// Fills the drum at rest and lets the bed collapse and settle, then writes
  /// it. The fill starts at rest, so a small kinetic energy means nothing
  /// until the grains have had time to fall: the bed counts as settled once
  /// the time of a free fall through the drum's radius has passed and its
  /// kinetic energy per particle is below 0.01 m(d_min) g d_min (at m g d a
  /// bed of 500 is still collapsing, with an eighth of its final contacts),
  /// or after --max-steps.
  int settle(const Options &options)
  {
    const Scene scene = read_scene(options.text("--scene"));
    omp_set_num_threads(static_cast<int>(options.count("--threads", 1, 1)));
    const std::int64_t max_steps = options.count("--max-steps", 1, 2'000'000);

    const double stiffness_scale = options.real("--stiffness-scale", 1e-6, 1, 1);
    const dem::SimulationSettings settings = settling_settings(scene, stiffness_scale);
    check_stability(settings, scene);
    dem::Walls walls = scene_walls(scene);
    const dem::DrumGeometry geometry{2 * scene.drum_radius, scene.drum_length,
                                     scene.angular_velocity, scene.period};
    std::mt19937_64 random(1);
    dem::ParticleSet particles =
        dem::fill_drum(scene_sample_sizes(scene, random), geometry, dem::wall_inner_radius(walls),
                       scene.density, random);
    dem::Simulation engine(std::move(particles), std::move(walls), settings);

    const double d_min = scene.minimum_diameter();
    const double settled_energy = 0.01 * scene.density * M_PI / 6 * std::pow(d_min, 3) *
                                  scene.gravity * d_min * engine.particles().size();
    const double fall_time = std::sqrt(2 * scene.drum_radius / scene.gravity);
    constexpr std::int64_t steps_per_check = 1000;
    base::ProgressReporter progress("settling (at most --max-steps)", max_steps, "steps", std::cerr,
                                    base::ProgressReporter::style_for_stderr(false));
    const auto start = std::chrono::steady_clock::now();
    bool settled = false;
    while (!settled && engine.step_count() < max_steps)
      {
        for (std::int64_t s = 0; s < steps_per_check && engine.step_count() < max_steps; ++s)
          engine.step();
        settled = engine.time() >= fall_time && engine.energy().kinetic() < settled_energy;
        progress.update(engine.step_count());
      }
    progress.finish();

    dem::LammpsData data;
    data.title = "settled state of the reference drum from dem_drum_scene settle";
    data.particles = engine.particles();
    data.n_types = static_cast<std::int32_t>(scene.diameters.size());
    for (std::size_t i = 0; i < data.particles.size(); ++i)
      {
        data.id.push_back(static_cast<std::int64_t>(i) + 1);
        data.density.push_back(scene.density);
      }
    // in.settle's box, which LIGGGHTS' read_data needs to hold every atom.
    data.box_high =
        dem::Vector(1.05 * scene.drum_radius, 0.55 * scene.drum_length, 1.05 * scene.drum_radius);
    data.box_low = -data.box_high;
    dem::write_lammps_data(options.text("--output"), data);

    const Json summary = {
        {"n", data.particles.size()},
        {"settled", settled},
        {"steps", engine.step_count()},
        {"time_step", settings.time_step},
        {"simulated_seconds", engine.time()},
        {"kinetic_energy", engine.energy().kinetic()},
        {"settled_below", settled_energy},
        {"lost_particles", engine.n_lost_particles()},
        {"wall_seconds",
         std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
    std::cout << summary.dump() << '\n';
    if (!settled)
      std::cerr << "warning: the bed did not settle within " << max_steps << " steps\n";
    return 0;
  }
} // namespace

int main(int argc, char **argv)
{
  const std::string command = argc > 1 ? argv[1] : "";
  try
    {
      if (command == "run")
        return run(Options(
            argc, argv, {"--scene", "--data", "--spin-steps", "--steps", "--threads", "--output"},
            {"--write-data", "--dashpot"}));
      if (command == "analyse")
        return analyse(Options(argc, argv, {"--data"}, {}));
      if (command == "settle")
        return settle(Options(argc, argv, {"--scene", "--output"},
                              {"--threads", "--max-steps", "--stiffness-scale"}));
      std::cerr << usage;
      return 2;
    }
  catch (const base::InputError &error)
    {
      std::cerr << "dem_drum_scene " << command << ": " << error.what() << '\n';
      return 2;
    }
  catch (const std::exception &error)
    {
      std::cerr << "dem_drum_scene " << command << ": " << error.what() << '\n';
      return 1;
    }
}
