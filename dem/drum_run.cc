#include <base/atomic_file.h>
#include <base/physical_constants.h>
#include <dem/drum_run.h>
#include <dem/particle_xdmf.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <numeric>
#include <sstream>

namespace dem
{
  namespace
  {
    constexpr double gravity = base::standard_gravity;

    /// The statistics file: one row per output, rewritten whole (atomically)
    /// each time so that it is never half-written.
    class StatisticsFile
    {
    public:
      /// A new file, or with @p keep_until_step >= 0 the rows of the existing
      /// one up to that step (a resumed run).
      StatisticsFile(std::filesystem::path path, std::int64_t keep_until_step)
          : path(std::move(path))
      {
        if (keep_until_step >= 0)
          {
            std::ifstream existing(this->path);
            std::string line;
            while (std::getline(existing, line))
              if (line.rfind("#", 0) == 0 || std::stoll(line) <= keep_until_step)
                rows << line << '\n';
            return;
          }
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
        base::write_text_file_atomically(path, [&](std::ostream &out) { out << rows.str(); });
      }

    private:
      std::filesystem::path path;
      std::ostringstream rows;
    };

    /// The particles and (with @p with_contacts) the contacts of the last
    /// step, which recorded its contact forces, at N_r = @p rotations, in an
    /// HDF5 file (layout in docs/output_format.md).
    void write_snapshot(const std::filesystem::path &path, const Simulation &engine,
                        double rotations, bool with_contacts = true)
    {
      const ParticleSet &p = engine.particles();
      auto vectors = [](const std::vector<Vector> &values) {
        std::vector<double> flat;
        for (const Vector &v : values)
          flat.insert(flat.end(), v.data(), v.data() + 3);
        return flat;
      };
      const std::size_t n = p.size();
      std::filesystem::create_directories(path.parent_path());
      base::Hdf5Writer file(path);
      std::vector<std::int64_t> index(n);
      std::iota(index.begin(), index.end(), 0);
      file.write("particles/index", index);
      file.write("particles/position", vectors(p.position), {n, 3});
      file.write("particles/velocity", vectors(p.velocity), {n, 3});
      file.write("particles/angular_velocity", vectors(p.angular_velocity), {n, 3});
      file.write("particles/radius", p.radius);
      file.write("particles/size_class",
                 std::vector<std::int64_t>(p.size_class.begin(), p.size_class.end()));
      std::vector<std::int64_t> first, second;
      std::vector<Vector> point, force, branch;
      const std::vector<Simulation::ContactRecord> contacts =
          with_contacts ? engine.contacts() : std::vector<Simulation::ContactRecord>();
      for (const auto &contact : contacts)
        {
          first.push_back(contact.i);
          second.push_back(contact.j);
          point.push_back(contact.point);
          force.push_back(contact.force);
          branch.push_back(contact.branch);
        }
      file.write("contacts/first", first);
      file.write("contacts/second", second);
      file.write("contacts/point", vectors(point), {point.size(), 3});
      file.write("contacts/force", vectors(force), {force.size(), 3});
      file.write("contacts/branch", vectors(branch), {branch.size(), 3});
      // The network as lines between particle centres, for particles.xdmf:
      // pairs that touch across the ends of a periodic axis are left out,
      // since their line would cross the drum.
      std::vector<std::int64_t> pairs;
      std::vector<Vector> pair_force;
      for (const auto &contact : contacts)
        if (contact.j >= 0 &&
            (p.position[contact.i] - p.position[contact.j] - contact.branch).norm() <
                p.radius[contact.i] + p.radius[contact.j])
          {
            pairs.insert(pairs.end(), {std::int64_t(contact.i), std::int64_t(contact.j)});
            pair_force.push_back(contact.force);
          }
      file.write("contacts/particle_pairs", pairs, {pair_force.size(), 2});
      file.write("contacts/particle_pair_force", vectors(pair_force), {pair_force.size(), 3});
      file.write_attribute("/", "time_s", engine.time());
      file.write_attribute("/", "step", engine.step_count());
      file.write_attribute("/", "rotations", rotations);
      file.write_attribute("/", "drum_angle_rad", engine.walls().angle());
      file.commit();
    }

    /// Empty if the state is sound, else what failed.
    std::string blow_up_of(const Simulation &simulation, const Simulation::PeakOverlap &peak,
                           double d_min, double maximum_overlap, double kinetic_energy_bound)
    {
      std::ostringstream text;
      const std::string non_finite = simulation.non_finite_state();
      const double kinetic_energy = simulation.energy().kinetic();
      if (!non_finite.empty())
        text << "non-finite state: " << non_finite;
      else if (kinetic_energy > kinetic_energy_bound)
        text << "kinetic energy " << kinetic_energy << " J, above the bound "
             << kinetic_energy_bound
             << " J (ten times what a fall through the drum diameter and the wall's speed give "
                "every particle)";
      else if (simulation.n_lost_particles() > 0)
        text << simulation.n_lost_particles() << " particle(s) left the drum, the first particle "
             << simulation.first_lost_particle() << " at ("
             << simulation.particles().position[simulation.first_lost_particle()].transpose()
             << ") m";
      else if (peak.overlap > maximum_overlap * d_min)
        text << "overlap of particle " << peak.particle << " reached " << peak.overlap / d_min
             << " d_min at step " << peak.step
             << ", above DEM/Maximum overlap = " << maximum_overlap;
      else
        return "";
      text << ", at t = " << simulation.time() << " s (step " << simulation.step_count() << ")";
      return text.str();
    }
  } // namespace

  void remove_old_snapshots(const std::filesystem::path &folder)
  {
    if (!std::filesystem::is_directory(folder))
      return;
    remove_old_snapshots(folder / "lagged");
    std::vector<std::filesystem::path> old;
    for (const auto &entry : std::filesystem::directory_iterator(folder))
      if (entry.path().extension() == ".h5" &&
          entry.path().filename().string().rfind("rotation_", 0) == 0)
        old.push_back(entry.path());
    for (const auto &file : old)
      std::filesystem::remove(file);
  }

  namespace
  {
    constexpr const char *checkpoint_format = "drum-segregation drum run";
    constexpr std::int64_t checkpoint_version = 3;

    /// The name of the snapshot at the first output after @p part / @p k
    /// rotations: rotation_N, or rotation_N_M for the M-th of k > 1.
    std::string snapshot_name(std::int64_t part, std::int64_t k)
    {
      return "rotation_" + std::to_string(part / k) +
             (k > 1 ? "_" + std::to_string(part % k) : std::string());
    }

    /// A lagged snapshot still to come: the @p lag-th after snapshot
    /// @p part, due at @p step.
    struct PendingLag
    {
      std::int64_t part, lag;

      std::filesystem::path path(const std::filesystem::path &output, std::int64_t k) const
      {
        return output / "snapshots" / "lagged" /
               (snapshot_name(part, k) + "_lag_" + std::to_string(lag) + ".h5");
      }
    };
    /// By their step: those of the next snapshot may fall before the last of
    /// the previous one's.
    using PendingLags = std::multimap<std::int64_t, PendingLag>;

    /// The checkpoint's checksum as 16 hex digits: FNV-1a 64 over the
    /// datasets' checksum (Hdf5Reader::checksum) and the attributes that
    /// the run reads back.
    std::string checkpoint_checksum(std::uint64_t datasets, const std::string &parameters,
                                    const std::string &random_state)
    {
      std::uint64_t hash = base::fnv1a_64(&datasets, sizeof datasets);
      hash = base::fnv1a_64(parameters.data(), parameters.size(), hash);
      hash = base::fnv1a_64(random_state.data(), random_state.size(), hash);
      std::ostringstream text;
      text << std::hex << std::setw(16) << std::setfill('0') << hash;
      return text.str();
    }

    /// Where a drum run stands, beyond the engine's own state.
    struct RunState
    {
      std::int64_t phase = 0; ///< 0 settling, 1 turning
      bool settled = false;
      std::int64_t settling_steps = 0;
      double settling_time = 0;
      std::int64_t rotation_start = 0;
      double largest_overlap_share = 0;
      PendingLags lagged; ///< the lagged snapshots due after this step
    };

    void write_checkpoint(const std::filesystem::path &path, const Simulation &engine,
                          const DrumObservables &observables, const RunState &state,
                          const std::mt19937_64 &random, const std::string &parameters)
    {
      base::Hdf5Writer file(path);
      engine.write_checkpoint(file, "dem");
      observables.write_checkpoint(file, "observables");
      file.write("run/phase", std::vector<std::int64_t>{state.phase});
      file.write("run/settled", std::vector<std::int64_t>{state.settled});
      file.write("run/settling_steps", std::vector<std::int64_t>{state.settling_steps});
      file.write("run/settling_time", std::vector<double>{state.settling_time});
      file.write("run/rotation_start", std::vector<std::int64_t>{state.rotation_start});
      file.write("run/largest_overlap_share", std::vector<double>{state.largest_overlap_share});
      std::vector<std::int64_t> lagged;
      for (const auto &[step, pending] : state.lagged)
        lagged.insert(lagged.end(), {step, pending.part, pending.lag});
      file.write("run/pending_lags", lagged, {state.lagged.size(), 3});
      std::ostringstream random_state;
      random_state << random;
      file.write_attribute("/", "format", std::string(checkpoint_format));
      file.write_attribute("/", "version", checkpoint_version);
      file.write_attribute("/", "parameters", parameters);
      file.write_attribute("/", "random_state", random_state.str());
      file.write_attribute("/", "checksum",
                           checkpoint_checksum(file.checksum(), parameters, random_state.str()));
      file.commit();
    }

    /// Throws std::runtime_error saying why, unless @p file is a checkpoint
    /// of this format and version, whose contents match its checksum,
    /// written with @p parameters.
    void check_checkpoint_header(const base::Hdf5Reader &file, const std::string &parameters,
                                 const std::string &default_parameters)
    {
      if (file.read_attribute<std::string>("/", "format") != checkpoint_format ||
          file.read_attribute<std::int64_t>("/", "version") != checkpoint_version)
        throw std::runtime_error("it is not a checkpoint of version " +
                                 std::to_string(checkpoint_version) + " of a drum run");
      const std::string stored = file.read_attribute<std::string>("/", "parameters");
      const std::string computed = checkpoint_checksum(
          file.checksum(), stored, file.read_attribute<std::string>("/", "random_state"));
      const std::string recorded = file.read_attribute<std::string>("/", "checksum");
      if (computed != recorded)
        throw std::runtime_error("its contents do not match its checksum (" + computed +
                                 ", recorded " + recorded +
                                 "): the file is damaged; resume from a copy, or start afresh");
      if (const std::string differing =
              differing_parameters(stored, parameters, default_parameters);
          !differing.empty())
        throw std::runtime_error("it was written with other parameters: " + differing);
    }

    RunState read_checkpoint(const std::filesystem::path &path, Simulation &engine,
                             DrumObservables &observables, std::mt19937_64 &random,
                             const DrumRunControl &control)
    {
      try
        {
          const base::Hdf5Reader file(path);
          check_checkpoint_header(file, control.parameters, control.default_parameters);
          engine.read_checkpoint(file, "dem");
          observables.read_checkpoint(file, "observables");
          std::istringstream random_state(file.read_attribute<std::string>("/", "random_state"));
          random_state >> random;
          auto one_integer = [&](const std::string &name) {
            return file.read<std::int64_t>(name).values.at(0);
          };
          auto one_double = [&](const std::string &name) {
            return file.read<double>(name).values.at(0);
          };
          RunState state;
          state.phase = one_integer("run/phase");
          state.settled = one_integer("run/settled");
          state.settling_steps = one_integer("run/settling_steps");
          state.settling_time = one_double("run/settling_time");
          state.rotation_start = one_integer("run/rotation_start");
          state.largest_overlap_share = one_double("run/largest_overlap_share");
          const std::vector<std::int64_t> lagged =
              file.read<std::int64_t>("run/pending_lags").values;
          if (lagged.size() % 3 != 0)
            throw std::runtime_error("run/pending_lags is not a list of (step, snapshot, lag)");
          for (std::size_t i = 0; i < lagged.size(); i += 3)
            state.lagged.emplace(lagged[i], PendingLag{lagged[i + 1], lagged[i + 2]});
          return state;
        }
      catch (const std::exception &error)
        {
          throw base::InputError("cannot resume from " + path.string() + ": " + error.what());
        }
    }
  } // namespace

  std::string differing_parameters(const std::string &stored, const std::string &expected,
                                   const std::string &defaults)
  {
    auto values_of = [](const std::string &text) {
      std::map<std::string, std::string> values;
      std::istringstream lines(text);
      for (std::string line; std::getline(lines, line);)
        if (const std::size_t at = line.find(" = "); at != std::string::npos)
          values[line.substr(0, at)] = line.substr(at + 3);
      return values;
    };
    const auto there = values_of(stored), here = values_of(expected),
               default_value = values_of(defaults);
    std::map<std::string, std::pair<std::string, std::string>> differing;
    for (const auto &[name, value] : there)
      if (!here.count(name) || here.at(name) != value)
        differing[name] = {value, here.count(name) ? here.at(name) : "none"};
    for (const auto &[name, value] : here)
      if (!there.count(name) && !(default_value.count(name) && default_value.at(name) == value))
        differing[name] = {"none", value};
    std::string text;
    for (const auto &[name, values] : differing)
      text += (text.empty() ? "" : "; ") + name + " = " + values.first + " there, " +
              values.second + " now";
    return text;
  }

  void check_checkpoint(const std::filesystem::path &checkpoint, const std::string &parameters,
                        const std::string &default_parameters)
  {
    try
      {
        check_checkpoint_header(base::Hdf5Reader(checkpoint), parameters, default_parameters);
      }
    catch (const std::exception &error)
      {
        throw base::InputError("cannot resume from " + checkpoint.string() + ": " + error.what());
      }
  }

  namespace
  {
    /// The time step's limits and warnings (on the console too, quiet or not:
    /// summary.json is read after the run), and the length a periodic slice
    /// needs.
    void check_time_step_and_length(const SampleParameters &sample,
                                    const SimulationParameters &simulation, DrumRunResult &result)
    {
      const double d_min = sample.minimum_diameter;
      result.limits = time_step_limits(simulation.contact, d_min, simulation.density,
                                       simulation.maximum_overlap);
      result.warnings =
          check_time_step(result.limits, simulation.time_step, simulation.allow_unstable_time_step,
                          simulation.allow_beyond_cluster_limits);
      result.steps_per_smallest_contact = dem::steps_per_smallest_contact(
          simulation.contact, d_min, simulation.density, simulation.time_step);
      const bool periodic = simulation.axial_boundary == AxialBoundary::periodic;
      if (periodic && !(result.geometry.length >
                        2 * (sample.size_ratio * d_min + simulation.neighbor_skin * d_min)))
        throw base::InputError("DEM/Axial boundary = periodic: the drum's length " +
                               std::to_string(result.geometry.length) +
                               " m must exceed twice the reach of a pair of the largest "
                               "particles, 2 (d_max + skin); set a longer Drum/Length");
      if (!periodic && result.geometry.length < 10 * sample.size_ratio * d_min)
        result.warnings.push_back(
            "the drum is shorter than 10 d_max: the lateral walls hold the bed");
      for (const std::string &warning : result.warnings)
        std::cerr << "warning: " << warning << '\n';
    }

    /// The loop of a drum run, one output interval at a time: settling with
    /// the drum at rest until the kinetic energy per particle is below the
    /// set fraction of m(d_min) g d_min, then turning at Omega; the outputs,
    /// checkpoints and stops between the intervals.
    class DrumLoop
    {
    public:
      DrumLoop(Simulation &engine, DrumObservables &observables, RunState &state,
               DrumRunResult &result, std::mt19937_64 &random, const DrumParameters &drum,
               const SimulationParameters &simulation, double d_min, double output_interval,
               bool from_file, const DrumRunControl &control)
          : engine(engine)
          , observables(observables)
          , state(state)
          , result(result)
          , random(random)
          , simulation(simulation)
          , control(control)
          , d_min(d_min)
          , from_file(from_file)
          , dt(simulation.time_step)
          , period(result.geometry.period)
          , steps_per_output(std::max<std::int64_t>(1, std::llround(output_interval / dt)))
          , settling_limit(std::llround(drum.maximum_settling_time / dt))
          , rotation_steps(std::llround(drum.rotations * period / dt))
          , k(control.snapshots_per_rotation)
          , lag_steps(
                std::max<std::int64_t>(1, std::llround(control.displacement_lag * period / dt)))
          , statistics(control.output_directory / "dem_statistics.csv",
                       control.resume ? engine.step_count() : -1)
          , settling_progress("DEM settling", settling_limit, "steps", std::cerr,
                              control.progress_style)
          , turning_progress("DEM turning", rotation_steps, "steps", std::cerr,
                             control.progress_style)
          , first_step(engine.step_count())
          , phase_first_step(first_step)
      {
        const std::size_t n = engine.particles().size();
        settled_energy = drum.settling_energy_fraction * simulation.density * M_PI / 6 *
                         std::pow(d_min, 3) * gravity * d_min * n;
        // The filled bed starts at rest: it cannot count as settled before it
        // has had the time to fall through the drum.
        free_fall_time = std::sqrt(2 * result.geometry.diameter / gravity);
        // No particle of a bounded run has more kinetic energy than a fall
        // through the drum diameter and the wall's speed give it; ten times
        // that for all is a blow-up that neither overlaps nor lost particles
        // may show yet.
        const double wall_speed = 0.5 * result.geometry.diameter * result.geometry.angular_velocity;
        const double total_mass =
            std::accumulate(engine.particles().mass.begin(), engine.particles().mass.end(), 0.0);
        kinetic_energy_bound =
            10 * total_mass * (gravity * result.geometry.diameter + 0.5 * wall_speed * wall_speed);
        settling_progress.restart(engine.step_count());
        turning_progress.restart(engine.step_count() - state.rotation_start);
      }

      void run()
      {
        const std::filesystem::path checkpoint = control.output_directory / "checkpoint.h5";
        double last_checkpoint = 0;
        while (true)
          {
            if (state.phase == 0 && (state.settled || engine.step_count() >= settling_limit))
              start_turning();
            if (state.phase == 1 && turned() >= rotation_steps)
              break;
            if (state.phase == 1)
              engine.walls().angular_velocity = result.geometry.angular_velocity;
            const std::int64_t n_steps =
                state.phase == 0 ? std::min(steps_per_output, settling_limit - engine.step_count())
                                 : std::min(steps_per_output, rotation_steps - turned());
            advance(n_steps);

            const double rotations = state.phase == 1 ? turned() * dt / period : 0.0;
            statistics.append(engine, static_cast<int>(state.phase), rotations, d_min,
                              result.geometry.angular_velocity, 0.5 * result.geometry.diameter);
            const Simulation::PeakOverlap peak = engine.take_peak_overlap();
            state.largest_overlap_share =
                std::max(state.largest_overlap_share, peak.overlap / d_min);
            if (!phase_estimated)
              state.phase == 0
                  ? estimate("DEM settling: at most ", settling_limit - engine.step_count())
                  : estimate("DEM turning: about ", rotation_steps - turned());
            if (state.phase == 0)
              {
                settling_progress.update(engine.step_count());
                state.settled =
                    engine.time() >= free_fall_time && engine.energy().kinetic() < settled_energy;
              }
            else
              turning_progress.update(turned());

            result.blow_up =
                blow_up_of(engine, peak, d_min, simulation.maximum_overlap, kinetic_energy_bound);
            if (!result.blow_up.empty())
              break;
            if (state.phase == 1)
              write_turning_outputs(rotations, n_steps);
            // A stop at the wall-time limit, or asked for by a signal, checkpoints here.
            result.stopped_at_wall_time = elapsed() >= control.max_wall_time;
            result.stopped_by_signal = control.stop_signal ? *control.stop_signal : 0;
            const bool stop = result.stopped_at_wall_time || result.stopped_by_signal != 0;
            if (stop || elapsed() - last_checkpoint >= control.checkpoint_interval)
              {
                write_checkpoint(checkpoint, engine, observables, state, random,
                                 control.parameters);
                last_checkpoint = elapsed();
              }
            if (stop)
              break;
          }
        turning_progress.finish();
      }

      double elapsed() const
      {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      }
      std::int64_t steps_run() const { return engine.step_count() - first_step; }

    private:
      /// Steps since the drum began to turn.
      std::int64_t turned() const { return engine.step_count() - state.rotation_start; }

      void start_turning()
      {
        if (!from_file)
          settling_progress.finish();
        state.phase = 1;
        state.settling_steps = engine.step_count();
        state.settling_time = engine.time();
        state.rotation_start = engine.step_count();
        observables.begin_turning(engine.particles());
        turning_progress.restart(0);
        phase_first_step = engine.step_count();
        phase_started = elapsed();
        phase_estimated = false;
      }

      /// @p n_steps steps, with the lagged snapshots that fall due. The last
      /// step of an output interval records its contact forces, which the
      /// observables of the turning drum sum.
      void advance(std::int64_t n_steps)
      {
        PendingLags &lagged = state.lagged;
        for (std::int64_t s = 0; s < n_steps; ++s)
          {
            engine.record_contact_forces(state.phase == 1 && s == n_steps - 1);
            engine.step();
            while (!lagged.empty() && lagged.begin()->first <= engine.step_count())
              {
                write_snapshot(lagged.begin()->second.path(control.output_directory, k), engine,
                               turned() * dt / period, false);
                lagged.erase(lagged.begin());
              }
          }
        engine.record_contact_forces(false);
      }

      /// The first output interval of each phase calibrates the estimate of
      /// its wall time, printed before the long part.
      void estimate(const std::string &what, std::int64_t steps_left)
      {
        const std::int64_t calibrated = engine.step_count() - phase_first_step;
        const double seconds_per_step =
            (elapsed() - phase_started) / std::max<std::int64_t>(1, calibrated);
        if (control.progress_style != base::ProgressReporter::Style::quiet)
          std::cerr << what
                    << base::ProgressReporter::format_duration(seconds_per_step * steps_left)
                    << " (calibrated on " << calibrated << " steps)\n";
        if (state.phase == 1)
          result.estimated_turning_seconds =
              elapsed() - phase_started + seconds_per_step * steps_left;
        phase_estimated = true;
      }

      /// The observables' sample; a snapshot at the first output of each
      /// 1/k of a rotation, with its lagged ones to come, and at the end.
      void write_turning_outputs(double rotations, std::int64_t n_steps)
      {
        observables.sample(engine, rotations);
        observables.write_files(control.output_directory);
        const std::int64_t before = turned() - n_steps;
        const auto part = static_cast<std::int64_t>(std::floor(rotations * k));
        if (before == 0 || std::floor(before * dt / period * k) < part)
          {
            write_snapshot(control.output_directory / "snapshots" /
                               (snapshot_name(part, k) + ".h5"),
                           engine, rotations);
            write_particles_xdmf(control.output_directory);
            for (std::int64_t j = 1; j <= control.displacement_lags; ++j)
              state.lagged.emplace(engine.step_count() + j * lag_steps, PendingLag{part, j});
          }
        if (turned() >= rotation_steps)
          {
            write_snapshot(control.output_directory / "particles.h5", engine, rotations);
            write_particles_xdmf(control.output_directory);
          }
      }

      Simulation &engine;
      DrumObservables &observables;
      RunState &state;
      DrumRunResult &result;
      std::mt19937_64 &random;
      const SimulationParameters &simulation;
      const DrumRunControl &control;
      const double d_min;
      const bool from_file;
      const double dt, period;
      const std::int64_t steps_per_output, settling_limit, rotation_steps;
      const std::int64_t k, lag_steps;
      StatisticsFile statistics;
      base::ProgressReporter settling_progress, turning_progress;
      double settled_energy = 0, free_fall_time = 0, kinetic_energy_bound = 0;
      const std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
      const std::int64_t first_step;
      std::int64_t phase_first_step;
      double phase_started = 0;
      bool phase_estimated = false;
    };
  } // namespace

  DrumRunResult run_drum(const SampleParameters &sample, const DrumParameters &drum,
                         const SimulationParameters &simulation,
                         const ObservableParameters &observable_parameters, double output_interval,
                         const DrumRunControl &control)
  {
    DrumRunResult result;
    const double d_min = sample.minimum_diameter;
    result.geometry = drum_geometry(sample, drum);
    Walls walls = drum_walls(result.geometry, simulation);
    check_time_step_and_length(sample, simulation, result);

    const bool periodic = simulation.axial_boundary == AxialBoundary::periodic;
    const double axial_period = periodic ? result.geometry.length : 0;
    std::mt19937_64 random(static_cast<std::uint64_t>(sample.random_seed));
    const SampleSizes sizes = sample_sizes(sample, random);
    result.classes = sizes.classes;
    const bool from_file = !sample.start_state.empty();
    ParticleSet particles =
        from_file ? start_state_particles(sample.start_state, sizes, walls, axial_period,
                                          simulation.density, simulation.maximum_overlap * d_min)
                  : fill_drum(sizes, result.geometry, wall_inner_radius(walls), simulation.density,
                              random);
    result.n_particles = particles.size();
    result.sample = sample_distribution(result.classes, particles);

    SimulationSettings settings;
    settings.time_step = simulation.time_step;
    settings.contact = simulation.contact;
    settings.skin = simulation.neighbor_skin * d_min;
    settings.axial_period = axial_period;
    Simulation engine(std::move(particles), std::move(walls), settings);

    DrumObservables &observables = result.observables.emplace(
        result.geometry, result.classes, observable_parameters, drum.rotations);
    RunState state;
    // A start state is a packing to turn: it needs no settling.
    state.settled = from_file;
    if (control.resume)
      {
        state = read_checkpoint(control.output_directory / "checkpoint.h5", engine, observables,
                                random, control);
        result.resumed = true;
      }
    // The set-up is accepted: from here on the run writes.
    if (control.on_set_up)
      control.on_set_up();
    if (!control.resume)
      remove_old_snapshots(control.output_directory / "snapshots");
    else // the index of the snapshots kept, whatever the stopped run had written of it
      write_particles_xdmf(control.output_directory);
    write_sample_distribution(control.output_directory / "sample_distribution.csv", result.sample);

    DrumLoop loop(engine, observables, state, result, random, drum, simulation, d_min,
                  output_interval, from_file, control);
    loop.run();

    result.settled = state.settled;
    result.settling_steps = state.phase == 1 ? state.settling_steps : engine.step_count();
    result.settling_time = state.phase == 1 ? state.settling_time : engine.time();
    if (state.phase == 1 && !state.settled)
      {
        result.warnings.push_back("the bed did not settle within Drum/Maximum settling time");
        std::cerr << "warning: " << result.warnings.back() << '\n';
      }
    const double dt = simulation.time_step;
    result.rotation_steps = state.phase == 1 ? engine.step_count() - state.rotation_start : 0;
    result.rotations_done = result.rotation_steps * dt / result.geometry.period;
    result.wall_seconds = loop.elapsed();
    result.particle_steps_per_second =
        result.wall_seconds > 0
            ? loop.steps_run() * double(result.n_particles) / result.wall_seconds
            : 0;
    result.neighbor_rebuilds = engine.n_neighbor_rebuilds();
    result.tracked_pairs = engine.n_tracked_pairs();
    result.final_energy = engine.energy();
    result.final_contacts = engine.contact_statistics();
    result.lost_particles = engine.n_lost_particles();
    result.largest_overlap_share = state.largest_overlap_share;
    return result;
  }
} // namespace dem
