#pragma once

#include <dem/particle_set.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace dem
{
  /// Particles as a LAMMPS data file of atom_style granular holds them, the
  /// format of LIGGGHTS 3.8's read_data and write_data, so that this engine
  /// and LIGGGHTS start from each other's states and measure each other's.
  ///
  /// Atom i of the file is particle i of `particles`, whose size_class is the
  /// LAMMPS atom type minus 1. The density is kept as the file gives it: the
  /// mass computed from it does not give it back to the last bit.
  struct LammpsData
  {
    std::string title; ///< the first line of the file
    ParticleSet particles;
    std::vector<std::int64_t> id;     ///< LAMMPS atom id, > 0, of each particle
    std::vector<double> density;      ///< [kg/m^3]
    std::vector<std::int64_t> line;   ///< the file's line of each atom read (empty or 0: not read)
    std::int32_t n_types = 1;         ///< atom types 1 ... n_types (some may have no atoms)
    Vector box_low = Vector::Zero();  ///< xlo ylo zlo [m]
    Vector box_high = Vector::Zero(); ///< xhi yhi zhi [m]

    /// Appends an atom at rest, read from @p file_line (0: not from a file).
    void add(std::int64_t atom_id, std::int32_t type, double diameter, double atom_density,
             const Vector &x, std::int64_t file_line = 0);
  };

  /// Reads the header (atoms, atom types, an orthogonal box), the Atoms
  /// section (`id type diameter density x y z`, optionally followed by the
  /// image flags, which a box of fixed boundaries ignores) and the optional
  /// Velocities section (`id vx vy vz wx wy wz`). Throws InputError naming the
  /// file, the line and what was expected on any other content, an atom count
  /// that does not match, a duplicate id, or a velocity of an id not in Atoms.
  LammpsData read_lammps_data(const std::filesystem::path &file);

  /// Writes @p data atomically, every number to all 17 digits (a read gives
  /// the same bits back): header, Atoms, Velocities, the order LIGGGHTS'
  /// read_data expects.
  void write_lammps_data(const std::filesystem::path &file, const LammpsData &data);

  /// Reorders the particles, each with its id and density, by cells of the
  /// largest diameter, x fastest, then y, then z (as LAMMPS' atom sort does):
  /// neighbours then lie near each other in memory.
  void sort_spatially(LammpsData &data);

  /// @p word as a whole finite real or integer, as LAMMPS files write them;
  /// false (and @p value unspecified) for anything else.
  bool parse_number(const std::string &word, double &value);
  bool parse_number(const std::string &word, std::int64_t &value);
} // namespace dem
