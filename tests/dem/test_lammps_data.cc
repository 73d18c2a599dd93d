#include <dem/lammps_data.h>

#include <gtest/gtest.h>

#include <tests/support/input_error.h>
#include <tests/support/scratch_files.h>

#include <cmath>
#include <fstream>
#include <random>

namespace
{
  namespace fs = std::filesystem;
  using testing_support::input_error_of;

  using testing_support::fresh_directory;

  fs::path write_file(const fs::path &path, const std::string &text)
  {
    std::ofstream(path) << text;
    return path;
  }

  // As LIGGGHTS 3.8's write_data lays it out: image flags after the
  // position, spins after the velocity.
  const std::string liggghts_header =
      R"(LAMMPS data file via write_data, version Version LIGGGHTS-PUBLIC 3.8.0

3 atoms
2 atom types

-1.0e-04 1.0e-04 xlo xhi
-5.0e-05 5.0e-05 ylo yhi
-1.0e-04 1.0e-04 zlo zhi

Atoms # granular

7 1 1.0e-05 3.5e+03 1.0e-06 2.0e-06 3.0e-06 0 0 0
3 2 2.0e-05 3.5e+03 -1.0e-05 0 -4.0e-05 0 0 0
12 1 1.0e-05 2.5e+03 5.0e-05 -2.5e-05 0 0 0 0
)";
} // namespace

TEST(LammpsData, ReadsTheHeaderAndSectionsOfALiggghtsFile)
{
  const fs::path file =
      write_file(fresh_directory("lammps_read") / "state.data", liggghts_header + R"(
Velocities

3 0.1 0.2 0.3 10 20 30
12 0 0 -1e-3 0 0 0
7 -0.5 0 0 0 -40 0
)");
  const dem::LammpsData data = dem::read_lammps_data(file);
  EXPECT_EQ(data.title, "LAMMPS data file via write_data, version Version LIGGGHTS-PUBLIC 3.8.0");
  ASSERT_EQ(data.particles.size(), 3u);
  EXPECT_EQ(data.n_types, 2);
  EXPECT_EQ(data.box_low, dem::Vector(-1e-4, -5e-5, -1e-4));
  EXPECT_EQ(data.box_high, dem::Vector(1e-4, 5e-5, 1e-4));
  EXPECT_EQ(data.id, (std::vector<std::int64_t>{7, 3, 12}));
  EXPECT_EQ(data.particles.size_class, (std::vector<std::int32_t>{0, 1, 0}));
  EXPECT_EQ(data.particles.radius[1], 1e-5);
  EXPECT_EQ(data.density[2], 2500);
  EXPECT_NEAR(data.particles.mass[1], 3500 * M_PI / 6 * std::pow(2e-5, 3), 1e-12 * 1.5e-11);
  EXPECT_EQ(data.particles.position[1], dem::Vector(-1e-5, 0, -4e-5));
  // Velocities are matched by id, not by line.
  EXPECT_EQ(data.particles.velocity[0], dem::Vector(-0.5, 0, 0));
  EXPECT_EQ(data.particles.angular_velocity[0], dem::Vector(0, -40, 0));
  EXPECT_EQ(data.particles.velocity[1], dem::Vector(0.1, 0.2, 0.3));
  EXPECT_EQ(data.particles.angular_velocity[1], dem::Vector(10, 20, 30));
  EXPECT_EQ(data.particles.velocity[2], dem::Vector(0, 0, -1e-3));
}

TEST(LammpsData, WithoutVelocitiesTheAtomsAreAtRest)
{
  const fs::path file = write_file(fresh_directory("lammps_rest") / "state.data", liggghts_header);
  const dem::LammpsData data = dem::read_lammps_data(file);
  ASSERT_EQ(data.particles.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i)
    {
      EXPECT_EQ(data.particles.velocity[i], dem::Vector::Zero());
      EXPECT_EQ(data.particles.angular_velocity[i], dem::Vector::Zero());
    }
}

TEST(LammpsData, RoundTripIsBitExact)
{
  std::mt19937_64 random(5);
  std::uniform_real_distribution<double> coordinate(-1e-3, 1e-3), speed(-0.1, 0.1);
  dem::LammpsData data;
  data.title = "round trip";
  data.n_types = 5;
  data.box_low = dem::Vector(-1.0 / 3 * 1e-3, -0.1e-3, -M_PI * 1e-4);
  data.box_high = -data.box_low;
  for (int i = 0; i < 200; ++i)
    {
      const double diameter = 1e-5 * (1 + 4 * std::abs(coordinate(random)) * 1e3);
      data.add(1000 - 3 * i, 1 + i % 5, diameter, 3500 + coordinate(random),
               dem::Vector(coordinate(random), coordinate(random), coordinate(random)));
      data.particles.velocity.back() = dem::Vector(speed(random), speed(random), speed(random));
      data.particles.angular_velocity.back() =
          1e4 * dem::Vector(speed(random), speed(random), speed(random));
    }
  const fs::path directory = fresh_directory("lammps_round_trip");
  dem::write_lammps_data(directory / "first.data", data);
  const dem::LammpsData back = dem::read_lammps_data(directory / "first.data");

  EXPECT_EQ(back.title, data.title);
  EXPECT_EQ(back.n_types, data.n_types);
  EXPECT_EQ(back.box_low, data.box_low);
  EXPECT_EQ(back.box_high, data.box_high);
  EXPECT_EQ(back.id, data.id);
  EXPECT_EQ(back.density, data.density);
  EXPECT_EQ(back.particles.size_class, data.particles.size_class);
  EXPECT_EQ(back.particles.radius, data.particles.radius);
  EXPECT_EQ(back.particles.mass, data.particles.mass);
  EXPECT_EQ(back.particles.inverse_inertia, data.particles.inverse_inertia);
  EXPECT_EQ(back.particles.position, data.particles.position);
  EXPECT_EQ(back.particles.velocity, data.particles.velocity);
  EXPECT_EQ(back.particles.angular_velocity, data.particles.angular_velocity);
}

TEST(LammpsData, MalformedAtomLineIsRefusedWithItsLineNumber)
{
  std::string text = liggghts_header;
  text.replace(text.find("5.0e-05 -2.5e-05"), 7, "5.0e-O5");
  const fs::path file = write_file(fresh_directory("lammps_malformed") / "bad.data", text);
  const std::string message = input_error_of([&] { dem::read_lammps_data(file); });
  EXPECT_NE(message.find(file.string() + ":14: expected atom 3 of 3 in the Atoms section"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("found '12 1 1.0e-05 2.5e+03 5.0e-O5"), std::string::npos) << message;
}

TEST(LammpsData, FewerAtomsThanTheHeaderSaysAreRefused)
{
  std::string text = liggghts_header;
  text.replace(text.find("3 atoms"), 7, "4 atoms");
  const fs::path file = write_file(fresh_directory("lammps_short") / "short.data", text);
  const std::string message = input_error_of([&] { dem::read_lammps_data(file); });
  EXPECT_NE(message.find("expected atom 4 of 4"), std::string::npos) << message;
  EXPECT_NE(message.find("found 'the end of the file'"), std::string::npos) << message;
}

TEST(LammpsData, VelocityOfAnIdNotInAtomsIsRefused)
{
  const fs::path file =
      write_file(fresh_directory("lammps_unknown_id") / "bad.data", liggghts_header + R"(
Velocities

3 0 0 0 0 0 0
8 0 0 0 0 0 0
7 0 0 0 0 0 0
)");
  const std::string message = input_error_of([&] { dem::read_lammps_data(file); });
  EXPECT_NE(
      message.find(file.string() + ":19: expected the id of an atom of the Atoms section, not 8"),
      std::string::npos)
      << message;
}

TEST(LammpsData, OtherAtomStylesAreRefused)
{
  std::string text = liggghts_header;
  text.replace(text.find("# granular"), 10, "# atomic");
  const fs::path file = write_file(fresh_directory("lammps_style") / "atomic.data", text);
  EXPECT_NE(input_error_of([&] { dem::read_lammps_data(file); }).find(":10: expected 'Atoms'"),
            std::string::npos);
}

TEST(LammpsData, SpatialSortKeepsEachIdWithItsParticle)
{
  std::mt19937_64 random(3);
  std::uniform_real_distribution<double> coordinate(-1e-3, 1e-3);
  dem::LammpsData data;
  data.n_types = 2;
  for (int i = 0; i < 500; ++i)
    {
      data.add(i + 1, 1 + i % 2, i % 2 ? 2e-5 : 1e-5, 3500,
               dem::Vector(coordinate(random), coordinate(random), coordinate(random)));
      data.particles.velocity.back() = dem::Vector(i, 0, 0);
    }
  const dem::LammpsData original = data;
  dem::sort_spatially(data);

  ASSERT_EQ(data.particles.size(), original.particles.size());
  std::vector<bool> seen(original.particles.size(), false);
  double previous_z = -INFINITY;
  for (std::size_t i = 0; i < data.particles.size(); ++i)
    {
      const std::size_t was = data.id[i] - 1;
      EXPECT_FALSE(seen[was]);
      seen[was] = true;
      EXPECT_EQ(data.particles.position[i], original.particles.position[was]);
      EXPECT_EQ(data.particles.velocity[i], original.particles.velocity[was]);
      EXPECT_EQ(data.particles.radius[i], original.particles.radius[was]);
      EXPECT_EQ(data.particles.size_class[i], original.particles.size_class[was]);
      // Layers of one cell (the largest diameter) in z, from the bottom up.
      EXPECT_GT(data.particles.position[i].z(), previous_z - 2e-5);
      previous_z = std::max(previous_z, data.particles.position[i].z());
    }
}
