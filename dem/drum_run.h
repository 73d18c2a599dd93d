#pragma once

#include <base/progress_reporter.h>
#include <dem/drum_observables.h>
#include <dem/drum_setup.h>
#include <dem/parameters.h>
#include <dem/simulation.h>
#include <dem/stability.h>

#include <csignal>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace dem
{
  /// What a drum run produced, for summary.json.
  struct DrumRunResult
  {
    DrumGeometry geometry;
    SizeClasses classes;
    std::vector<SampleDistributionRow> sample; ///< the generated sample against eq. 4
    std::size_t n_particles = 0;
    std::vector<TimeStepLimit> limits;
    ContactResolution steps_per_smallest_contact{0, 0};
    std::vector<std::string> warnings;

    bool settled = false;
    double settling_time = 0; ///< [s] simulated
    std::int64_t settling_steps = 0;
    std::int64_t rotation_steps = 0;
    double rotations_done = 0;

    double wall_seconds = 0;
    double estimated_turning_seconds = NAN; ///< from the first output interval of the turning
    double particle_steps_per_second = 0;
    std::int64_t neighbor_rebuilds = 0;
    std::size_t tracked_pairs = 0; ///< pairs within the skin at the end: the neighbour list's size

    Energy final_energy;
    ContactStatistics final_contacts;
    double largest_overlap_share = 0; ///< the largest overlap of the run over d_min
    std::int64_t lost_particles = 0;
    std::string blow_up;               ///< empty, or what failed: particle, quantity, time
    bool stopped_at_wall_time = false; ///< the run wrote a checkpoint and stopped: resume it
    int stopped_by_signal = 0;         ///< the signal after which it did so, or 0
    bool resumed = false;              ///< it started from <output>/checkpoint.h5
    std::optional<DrumObservables> observables; ///< the seed's observables of the turning drum
  };

  /// How a drum run is driven besides its physics.
  struct DrumRunControl
  {
    std::filesystem::path output_directory;
    base::ProgressReporter::Style progress_style = base::ProgressReporter::Style::quiet;
    double checkpoint_interval = 900; ///< [s] of wall time between checkpoints; 0: every output
    double max_wall_time = INFINITY;  ///< [s]; then a checkpoint, and the run stops
    std::int64_t snapshots_per_rotation = 1; ///< particle snapshots while the drum turns
    /// After each snapshot, this many more at multiples of displacement_lag
    /// (a fraction of a rotation), particles only: the mean-square
    /// displacements behind the kinematic fit of the diffusion coefficient.
    std::int64_t displacement_lags = 0;
    double displacement_lag = 0;
    bool resume = false; ///< continue from <output>/checkpoint.h5
    /// What identifies the run, one "Section/Name = value" line per
    /// parameter: a checkpoint of other parameters is refused, naming them.
    std::string parameters;
    /// The same lines for the default parameters: a parameter that a
    /// checkpoint of an earlier version lacks is accepted at its default.
    std::string default_parameters;
    /// Read at each output: nonzero (the number of a signal that asked the
    /// run to stop), a checkpoint and the run stops, as at max_wall_time.
    const volatile std::sig_atomic_t *stop_signal = nullptr;
    /// Called once the set-up is accepted (and a resumed run's checkpoint
    /// read), before the run writes anything.
    std::function<void()> on_set_up;
  };

  /// The seed's drum, particle by particle: fill, check the time step against
  /// the stability limits, settle with the drum at rest, turn it at Omega for
  /// the set number of rotations. Every output interval it appends a row to
  /// <output>/dem_statistics.csv and checks for a blow-up (a non-finite
  /// value, an overlap above DEM/Maximum overlap of d_min, a particle outside
  /// the drum), after which it stops and reports it. While the drum turns it
  /// also samples the seed's observables (DrumObservables) at every output
  /// and rewrites their files in the output folder.
  ///
  /// At output times it writes <output>/checkpoint.h5 (atomically) once
  /// control.checkpoint_interval of wall time has passed since the last one,
  /// and when control.max_wall_time is reached, after which it stops. With
  /// control.resume it continues from that checkpoint, keeping the rows of
  /// dem_statistics.csv up to the checkpoint's step, so that a resumed run
  /// writes what an uninterrupted one would.
  ///
  /// Throws InputError for a refused set-up (unstable dt, a drum too small) or
  /// a checkpoint that does not belong to these parameters or cannot be read,
  /// before it writes anything (control.on_set_up comes after these checks).
  DrumRunResult run_drum(const SampleParameters &sample, const DrumParameters &drum,
                         const SimulationParameters &simulation,
                         const ObservableParameters &observables, double output_interval,
                         const DrumRunControl &control);

  /// Checks, without changing anything, that @p checkpoint can be resumed by
  /// the run of @p parameters (DrumRunControl::parameters): its format and
  /// version, its checksum, and its parameters. Throws InputError naming the
  /// file and what is wrong (the parameters that differ).
  void check_checkpoint(const std::filesystem::path &checkpoint, const std::string &parameters,
                        const std::string &default_parameters);

  /// The parameters that differ between the lines "Section/Name = value" of
  /// @p stored (a checkpoint's) and of @p expected (this run's), with both
  /// values, "; "-separated; empty if none. A line of @p expected that
  /// @p stored lacks (a parameter added since that checkpoint was written)
  /// differs only if its value is not the one in @p defaults.
  std::string differing_parameters(const std::string &stored, const std::string &expected,
                                   const std::string &defaults);

  /// Removes the snapshots (rotation_*.h5, and those of its lagged/) that a
  /// previous run left in @p folder, which the coarse-graining stage would
  /// otherwise take for this run's.
  void remove_old_snapshots(const std::filesystem::path &folder);
} // namespace dem
