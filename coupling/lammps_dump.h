#pragma once

#include <base/enum_names.h>
#include <base/progress_reporter.h>
#include <dem/parameters.h>

#include <Eigen/Core>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace coupling
{
  /// The drum's axis in a dump's frame. This project's frame has the axis
  /// along y and gravity along -z; x (gravity along -z) and z (gravity
  /// along -y) are turned into it.
  enum class DumpAxis
  {
    x,
    y,
    z
  };
  inline constexpr base::EnumNames<DumpAxis, 3> dump_axis_names{
      {{DumpAxis::x, "x"}, {DumpAxis::y, "y"}, {DumpAxis::z, "z"}}};

  /// How to read a folder of LAMMPS/LIGGGHTS text dumps as a DEM run: which
  /// files, their time base, and the drum they were made in, which a dump
  /// does not hold (docs/lammps_dumps.md).
  struct LammpsDumpParameters
  {
    static constexpr base::Range time_step_range{0, 1};
    static constexpr base::Range rotation_start_step_range{0, 2e9};
    static constexpr base::Range drum_size_range{0, 100};
    static constexpr base::Range angular_velocity_range{0, 1e6};

    std::string file_pattern = "*.dump"; ///< glob of the files in the folder (* and ?)
    /// The meaning of each column of a `dump local` of contacts, in order.
    std::string contact_columns = "id1 id2 periodic fx fy fz";
    double time_step = 0;                 ///< [s] of one dump step; 0: not given
    std::int64_t rotation_start_step = 0; ///< the step at which the drum began to turn
    double drum_diameter = 0;             ///< [m]; 0: not given
    double drum_length = 0;               ///< [m] between the end walls; 0: not given
    double angular_velocity = 0;          ///< Omega [rad/s]; 0: not given
    DumpAxis axis = DumpAxis::y;          ///< the drum's axis in the dump's frame
    std::string drum_centre = "0 0 0";    ///< the middle of the axis in the dump's frame [m]

    /// Checks the ranges and the texts; the values a dump needs (time step,
    /// drum size, speed) are checked by import_lammps_dumps, as a case that
    /// reads no dumps need not give them.
    void validate() const;
  };

  /// One timestep of a `dump custom` file, the particles sorted by id.
  struct DumpedParticles
  {
    std::filesystem::path file;
    std::size_t line = 0; ///< of its ITEM: TIMESTEP
    std::int64_t step = 0;
    std::vector<std::int64_t> id;
    std::vector<std::int64_t> type; ///< 0 when the dump has no type column
    std::vector<Eigen::Vector3d> position, velocity;
    std::vector<Eigen::Vector3d> angular_velocity; ///< zero without omegax/y/z
    std::vector<double> radius;
    bool has_angular_velocity = false;
  };

  /// One timestep of a `dump local` of pair contacts.
  struct DumpedContacts
  {
    std::filesystem::path file;
    std::size_t line = 0; ///< of its ITEM: TIMESTEP
    std::int64_t step = 0;
    std::vector<std::int64_t> first_id, second_id;
    std::vector<Eigen::Vector3d> force; ///< on first from second [N]
    std::vector<Eigen::Vector3d> point; ///< the contact point, where the dump has it
  };

  struct LammpsDumps
  {
    std::vector<DumpedParticles> particles; ///< in the order read
    std::vector<DumpedContacts> contacts;
  };

  /// Reads every timestep of @p file into @p dumps: `ITEM: ATOMS` blocks
  /// (dump custom) as particles, their columns found by name (id, x y z or
  /// xu yu zu, vx vy vz, radius or diameter; type and omegax omegay omegaz
  /// optional; others ignored), `ITEM: ENTRIES` blocks (dump local) as
  /// contacts, their columns named by @p contact_columns (id1, id2, fx, fy,
  /// fz required; cx, cy, cz the contact point; any other name is skipped).
  /// Throws base::InputError naming the file, the line and what was expected.
  void read_lammps_dump(const std::filesystem::path &file,
                        const std::vector<std::string> &contact_columns, LammpsDumps &dumps);

  /// The files of @p folder whose names match @p pattern, sorted by name.
  std::vector<std::filesystem::path> lammps_dump_files(const std::filesystem::path &folder,
                                                       const std::string &pattern);

  /// Converts the dumps in @p from into a run folder @p destination that the
  /// coarse-graining, fit and continuum stages read as a DEM run of this
  /// project: snapshots/rotation_N_M.h5 (rows sorted by id, with
  /// particles/id), snapshots/lagged/ for the dumps that follow a snapshot at
  /// Output/Displacement lag, and summary.json with "dem" and "parameters"
  /// (@p case_parameters, the case's resolved parameters as JSON). Size
  /// classes are the distinct diameters of the first dump; their number must
  /// be the case's Sample/Number of size classes. The seed's observables
  /// (observables.csv and the files beside it, dem.observables) come from
  /// every particle dump from the rotation's start on, with
  /// @p observable_parameters, as this engine's runs measure them; the
  /// reading and the observables report their progress in @p progress's
  /// style. Returns the import's report (also summary.json's dem.import).
  nlohmann::json import_lammps_dumps(
      const LammpsDumpParameters &parameters, const nlohmann::json &case_parameters,
      const std::filesystem::path &from, const std::filesystem::path &destination,
      const dem::ObservableParameters &observable_parameters = {},
      base::ProgressReporter::Style progress = base::ProgressReporter::Style::quiet);
} // namespace coupling
