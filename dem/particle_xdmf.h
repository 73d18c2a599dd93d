#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace dem
{
  /// One particle snapshot as the XDMF index sees it: the file (relative to
  /// the run's folder), its time and sizes.
  struct ParticleSnapshotEntry
  {
    std::filesystem::path file; ///< relative to the run's output folder
    double rotations = 0;       ///< N_r, the XDMF time
    double time = 0;            ///< [s]
    std::int64_t step = 0;
    std::size_t n_particles = 0;
    std::size_t n_pair_lines = 0; ///< rows of contacts/particle_pairs; 0 if absent
    bool has_index = false;       ///< particles/index, the vertices' connectivity
    bool has_velocity = false, has_angular_velocity = false;
  };

  /// The particle snapshots of the run in @p output_directory, in the order
  /// of time: snapshots/rotation_*.h5, then particles.h5 unless it is the
  /// last snapshot's step again (a run whose end falls on a snapshot).
  std::vector<ParticleSnapshotEntry>
  particle_snapshots(const std::filesystem::path &output_directory);

  /// Writes <output_directory>/particles.xdmf, atomically: a temporal
  /// collection, one step per snapshot of particle_snapshots() at its N_r,
  /// each a spatial collection of the particles (one vertex per particle,
  /// with index, radius, size_class, velocity and angular_velocity) and, where the
  /// snapshot holds contacts/particle_pairs, the contact network (one line
  /// per touching pair, with the force on the pair's first particle). The
  /// HDF5 datasets are referenced by paths relative to the folder, so that
  /// it can be moved. Rebuilt from the files on disk each time, so a resumed
  /// run rewrites what an uninterrupted one writes; with no snapshot yet it
  /// writes nothing.
  void write_particles_xdmf(const std::filesystem::path &output_directory);
} // namespace dem
