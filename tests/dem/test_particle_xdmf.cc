#include <base/hdf5_file.h>
#include <dem/particle_xdmf.h>
#include <tests/support/scratch_files.h>

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace
{
  namespace fs = std::filesystem;

  using testing_support::read_file;
  using testing_support::fresh_directory;

  /// A snapshot of @p n particles at @p step, with @p n_pairs touching pairs.
  void write_snapshot(const fs::path &path, std::size_t n, std::int64_t step, double rotations,
                      std::size_t n_pairs)
  {
    fs::create_directories(path.parent_path());
    base::Hdf5Writer file(path);
    std::vector<std::int64_t> index(n);
    for (std::size_t i = 0; i < n; ++i)
      index[i] = static_cast<std::int64_t>(i);
    file.write("particles/index", index);
    file.write("particles/position", std::vector<double>(3 * n, 0.5), {n, 3});
    file.write("particles/velocity", std::vector<double>(3 * n), {n, 3});
    file.write("particles/angular_velocity", std::vector<double>(3 * n), {n, 3});
    file.write("particles/radius", std::vector<double>(n, 1e-3));
    file.write("particles/size_class", std::vector<std::int64_t>(n));
    file.write("contacts/particle_pairs", std::vector<std::int64_t>(2 * n_pairs), {n_pairs, 2});
    file.write("contacts/particle_pair_force", std::vector<double>(3 * n_pairs), {n_pairs, 3});
    file.write_attribute("/", "time_s", 0.01 * step);
    file.write_attribute("/", "step", step);
    file.write_attribute("/", "rotations", rotations);
    file.commit();
  }

  std::size_t count(const std::string &text, const std::string &word)
  {
    std::size_t n = 0;
    for (std::size_t at = text.find(word); at != std::string::npos; at = text.find(word, at + 1))
      ++n;
    return n;
  }
} // namespace

// The index lists the snapshots by step (rotation_0_10 after rotation_0_2),
// the end's particles.h5 only when it is not the last snapshot again, each
// dataset by its path relative to the folder, and no network where a
// snapshot has no touching pair.
TEST(ParticlesXdmf, ListsTheSnapshotsInTimeByRelativePathsAndTheEndOnce)
{
  const fs::path run = fresh_directory("particles_xdmf");
  dem::write_particles_xdmf(run);
  EXPECT_FALSE(fs::exists(run / "particles.xdmf")) << "no snapshot yet, no index";

  write_snapshot(run / "snapshots" / "rotation_0_10.h5", 4, 300, 0.5, 0);
  write_snapshot(run / "snapshots" / "rotation_0_2.h5", 4, 100, 0.1, 3);
  write_snapshot(run / "particles.h5", 4, 300, 0.5, 0);
  dem::write_particles_xdmf(run);
  const std::vector<dem::ParticleSnapshotEntry> entries = dem::particle_snapshots(run);
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].file, fs::path("snapshots/rotation_0_2.h5"));
  EXPECT_EQ(entries[1].file, fs::path("snapshots/rotation_0_10.h5"));
  EXPECT_EQ(entries[0].n_pair_lines, 3u);

  const std::string xdmf = read_file(run / "particles.xdmf");
  EXPECT_LT(xdmf.find("<Time Value=\"0.10000000000000001\"/>"), xdmf.find("<Time Value=\"0.5\"/>"));
  EXPECT_EQ(count(xdmf, "<Time "), 2u);
  EXPECT_EQ(count(xdmf, "particles.h5"), 0u);
  EXPECT_EQ(xdmf.find(run.string()), std::string::npos) << "an absolute path";
  EXPECT_NE(xdmf.find(">snapshots/rotation_0_2.h5:/particles/position<"), std::string::npos);
  EXPECT_EQ(count(xdmf, "TopologyType=\"Polyline\" NumberOfElements=\"3\""), 1u);
  EXPECT_EQ(count(xdmf, "TopologyType=\"Polyvertex\" NumberOfElements=\"4\""), 2u);

  // An end between snapshots is a step of its own, the last.
  write_snapshot(run / "particles.h5", 4, 350, 0.55, 1);
  dem::write_particles_xdmf(run);
  const std::string with_end = read_file(run / "particles.xdmf");
  EXPECT_EQ(count(with_end, "<Time "), 3u);
  EXPECT_GT(with_end.find(">particles.h5:/particles/position<"),
            with_end.find("<Time Value=\"0.5\"/>"));
}
