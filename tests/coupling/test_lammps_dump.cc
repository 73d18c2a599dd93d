// The reader of LAMMPS/LIGGGHTS text dumps and their import as a run folder:
// columns by name in any order, several timesteps per file, errors that name
// the file and the line, and snapshots whose rows follow the ids.

#include <coupling/lammps_dump.h>

#include <base/hdf5_file.h>
#include <base/input_error.h>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>
#include <string>

namespace
{
  namespace fs = std::filesystem;

  fs::path fresh_directory(const std::string &name)
  {
    const fs::path directory = fs::temp_directory_path() / ("drum_lammps_dump_test_" + name);
    fs::remove_all(directory);
    fs::create_directories(directory);
    return directory;
  }

  std::string box()
  {
    return "ITEM: BOX BOUNDS ff ff ff\n-1e-3 1e-3\n-1e-3 1e-3\n-1e-3 1e-3\n";
  }

  /// A dump custom block of two particles, columns shuffled, with diameters.
  std::string shuffled_block(long step, double shift)
  {
    std::ostringstream text;
    text << "ITEM: TIMESTEP\n"
         << step << "\nITEM: NUMBER OF ATOMS\n2\n"
         << box() << "ITEM: ATOMS vz x id diameter vy z type y vx\n"
         << "0.3 " << 1e-4 + shift << " 7 2e-5 0.2 -1e-4 2 5e-5 0.1\n"
         << "-0.3 " << -1e-4 + shift << " 3 1e-5 -0.2 -2e-4 1 -5e-5 -0.1\n";
    return text.str();
  }

  void write(const fs::path &path, const std::string &text)
  {
    std::ofstream(path) << text;
  }

  const std::vector<std::string> default_contact_columns{"id1", "id2", "periodic",
                                                         "fx",  "fy",  "fz"};

  /// The message of the base::InputError that @p read throws ("" if none).
  template <typename Read>
  std::string input_error_of(Read &&read)
  {
    try
      {
        read();
      }
    catch (const base::InputError &error)
      {
        return error.what();
      }
    return "";
  }

  /// The case parameters an import reads: 2 size classes, lags of 0.02.
  nlohmann::json case_parameters(int n_classes)
  {
    return {{"Sample", {{"Number of size classes", n_classes}}},
            {"DEM", {{"Density", 2500.0}}},
            {"Output", {{"Displacement lag", 0.02}, {"Displacement lags", 1}}}};
  }

  coupling::LammpsDumpParameters drum_of_one_millimetre()
  {
    coupling::LammpsDumpParameters parameters;
    parameters.time_step = 1e-6;
    parameters.rotation_start_step = 1000;
    parameters.drum_diameter = 2e-3;
    parameters.drum_length = 1e-3;
    parameters.angular_velocity = 2 * M_PI; // a period of 1 s = 1e6 steps
    return parameters;
  }
} // namespace

TEST(LammpsDump, ColumnsAreFoundByNameInAnyOrderAndRowsSortedById)
{
  const fs::path file = fresh_directory("columns") / "drum.dump";
  write(file, shuffled_block(100, 0) + shuffled_block(200, 1e-5));
  coupling::LammpsDumps dumps;
  coupling::read_lammps_dump(file, default_contact_columns, dumps);
  ASSERT_EQ(dumps.particles.size(), 2u);
  EXPECT_TRUE(dumps.contacts.empty());
  const coupling::DumpedParticles &first = dumps.particles[0];
  EXPECT_EQ(first.step, 100);
  EXPECT_EQ(first.line, 1u);
  EXPECT_EQ(dumps.particles[1].line, 12u);
  ASSERT_EQ(first.id, (std::vector<std::int64_t>{3, 7}));
  EXPECT_EQ(first.type, (std::vector<std::int64_t>{1, 2}));
  EXPECT_DOUBLE_EQ(first.radius[0], 0.5e-5); // diameter / 2
  EXPECT_DOUBLE_EQ(first.radius[1], 1e-5);
  EXPECT_DOUBLE_EQ(first.position[1].x(), 1e-4);
  EXPECT_DOUBLE_EQ(first.position[1].y(), 5e-5);
  EXPECT_DOUBLE_EQ(first.position[1].z(), -1e-4);
  EXPECT_DOUBLE_EQ(first.velocity[0].x(), -0.1);
  EXPECT_DOUBLE_EQ(first.velocity[0].y(), -0.2);
  EXPECT_DOUBLE_EQ(first.velocity[0].z(), -0.3);
  EXPECT_FALSE(first.has_angular_velocity);
  EXPECT_EQ(first.angular_velocity[0].norm(), 0.0);
  EXPECT_DOUBLE_EQ(dumps.particles[1].position[1].x(), 1.1e-4);
}

TEST(LammpsDump, ContactEntriesFollowTheNamedColumns)
{
  const fs::path file = fresh_directory("contacts") / "contacts.dump";
  write(file, "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ENTRIES\n1\n" + box() +
                  "ITEM: ENTRIES c_pc[1] c_pc[2] c_pc[3] c_pc[4] c_pc[5] c_pc[6]\n"
                  "7 3 0 1e-9 -2e-9 3e-9\n");
  coupling::LammpsDumps dumps;
  coupling::read_lammps_dump(file, default_contact_columns, dumps);
  ASSERT_EQ(dumps.contacts.size(), 1u);
  EXPECT_EQ(dumps.contacts[0].first_id, (std::vector<std::int64_t>{7}));
  EXPECT_EQ(dumps.contacts[0].second_id, (std::vector<std::int64_t>{3}));
  EXPECT_DOUBLE_EQ(dumps.contacts[0].force[0].y(), -2e-9);
  EXPECT_TRUE(dumps.contacts[0].point.empty());

  // Five named columns for six in the file: refused at the header.
  const std::string message = input_error_of([&] {
    coupling::LammpsDumps more;
    coupling::read_lammps_dump(file, {"id1", "id2", "fx", "fy", "fz"}, more);
  });
  EXPECT_NE(message.find("contacts.dump:9: expected 5 columns"), std::string::npos) << message;
}

TEST(LammpsDump, BadInputNamesTheFileAndTheLine)
{
  const fs::path folder = fresh_directory("errors");
  std::string text = shuffled_block(100, 0);
  text.replace(text.find("-0.3 "), 5, "-0.3x ");
  write(folder / "bad_number.dump", text);
  std::string message = input_error_of([&] {
    coupling::LammpsDumps dumps;
    coupling::read_lammps_dump(folder / "bad_number.dump", default_contact_columns, dumps);
  });
  EXPECT_NE(message.find("bad_number.dump:11: expected atom 2 of 2: 9 numbers (column 1"),
            std::string::npos)
      << message;

  text = shuffled_block(100, 0);
  text.replace(text.find(" diameter"), 9, "");
  write(folder / "no_radius.dump", text);
  message = input_error_of([&] {
    coupling::LammpsDumps dumps;
    coupling::read_lammps_dump(folder / "no_radius.dump", default_contact_columns, dumps);
  });
  EXPECT_NE(message.find("no_radius.dump:9: expected 'ITEM: ATOMS' with the columns id"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("radius or diameter"), std::string::npos) << message;

  // A timestep cut short: the next block's header where a row should be.
  text = shuffled_block(100, 0);
  text.erase(text.rfind("-0.3"));
  write(folder / "short.dump", text + shuffled_block(200, 0));
  message = input_error_of([&] {
    coupling::LammpsDumps dumps;
    coupling::read_lammps_dump(folder / "short.dump", default_contact_columns, dumps);
  });
  EXPECT_NE(message.find("short.dump:11: expected atom 2 of 2"), std::string::npos) << message;
  EXPECT_NE(message.find("found 'ITEM: TIMESTEP'"), std::string::npos) << message;
}

TEST(LammpsDump, ImportWritesSnapshotsInTheProjectsLayout)
{
  const fs::path folder = fresh_directory("import");
  const fs::path from = folder / "dumps", run = folder / "run";
  fs::create_directories(from);
  // Steps 1000 + 0.3e6, + 0.02e6 (the lag) and + 0.1e6: N_r 0.3, 0.32, 0.4.
  write(from / "a.dump", shuffled_block(301000, 0) + shuffled_block(321000, 1e-6));
  write(from / "b.dump", shuffled_block(401000, 2e-6));
  write(from / "contacts.dump", "ITEM: TIMESTEP\n301000\nITEM: NUMBER OF ENTRIES\n1\n" + box() +
                                    "ITEM: ENTRIES c_pc[1] c_pc[2] c_pc[3] c_pc[4] c_pc[5] "
                                    "c_pc[6]\n7 3 0 1e-9 -2e-9 3e-9\n");
  write(from / "README.md", "not a dump");

  const nlohmann::json report =
      coupling::import_lammps_dumps(drum_of_one_millimetre(), case_parameters(2), from, run);
  EXPECT_EQ(report["particle_timesteps"], 3);
  ASSERT_EQ(report["snapshots"].size(), 2u);
  EXPECT_EQ(report["snapshots"][0]["file"], "snapshots/rotation_0_0.h5");
  EXPECT_EQ(report["snapshots"][0]["lagged"][0], "snapshots/lagged/rotation_0_0_lag_1.h5");
  EXPECT_EQ(report["snapshots"][1]["file"], "snapshots/rotation_0_1.h5");

  const base::Hdf5Reader snapshot(run / "snapshots" / "rotation_0_0.h5");
  EXPECT_EQ(snapshot.read<std::int64_t>("particles/id").values, (std::vector<std::int64_t>{3, 7}));
  EXPECT_EQ(snapshot.read<std::int64_t>("particles/size_class").values,
            (std::vector<std::int64_t>{0, 1}));
  EXPECT_NEAR(snapshot.read_attribute<double>("/", "rotations"), 0.3, 1e-12);
  EXPECT_NEAR(snapshot.read_attribute<double>("/", "drum_angle_rad"), 0.6 * M_PI, 1e-12);
  EXPECT_NEAR(snapshot.read_attribute<double>("/", "time_s"), 0.301, 1e-12);
  EXPECT_EQ(snapshot.read<std::int64_t>("contacts/first").values, (std::vector<std::int64_t>{1}));
  EXPECT_EQ(snapshot.read<std::int64_t>("contacts/second").values, (std::vector<std::int64_t>{0}));
  // No contact point in the dump: between the surfaces, r_i / (r_i + r_j)
  // of the way from particle 7 (r = 1e-5) to particle 3 (r = 0.5e-5).
  const std::vector<double> point = snapshot.read<double>("contacts/point").values;
  EXPECT_NEAR(point[0], 1e-4 + 2.0 / 3 * (-2e-4), 1e-15);
  const base::Hdf5Reader lagged(run / "snapshots" / "lagged" / "rotation_0_0_lag_1.h5");
  EXPECT_NEAR(lagged.read_attribute<double>("/", "rotations"), 0.32, 1e-12);
  EXPECT_TRUE(lagged.read<std::int64_t>("contacts/first").values.empty());

  std::ifstream in(run / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(in);
  EXPECT_EQ(summary["dem"]["particles"], 2);
  EXPECT_EQ(summary["dem"]["size_classes"]["diameter_m"], (std::vector<double>{1e-5, 2e-5}));
  EXPECT_DOUBLE_EQ(summary["dem"]["drum"]["period_s"].get<double>(), 1.0);
  EXPECT_EQ(summary["parameters"]["DEM"]["Density"], 2500.0);
}

TEST(LammpsDump, ImportTurnsAnAxisAlongXOrZIntoY)
{
  const fs::path folder = fresh_directory("axis");
  const fs::path from = folder / "dumps";
  fs::create_directories(from);
  write(from / "a.dump", shuffled_block(1000, 0));
  coupling::LammpsDumpParameters parameters = drum_of_one_millimetre();
  parameters.axis = coupling::DumpAxis::x;
  parameters.drum_length = 2e-3; // the dump's x extent is now the length
  coupling::import_lammps_dumps(parameters, case_parameters(2), from, folder / "run");
  const base::Hdf5Reader snapshot(folder / "run" / "snapshots" / "rotation_0_0.h5");
  const std::vector<double> x = snapshot.read<double>("particles/position").values;
  // Particle 7 at (1e-4, 5e-5, -1e-4) in the dump: (-y, x, z) here.
  EXPECT_DOUBLE_EQ(x[3], -5e-5);
  EXPECT_DOUBLE_EQ(x[4], 1e-4);
  EXPECT_DOUBLE_EQ(x[5], -1e-4);

  // An axis along z with gravity along -y: (x, -z, y), velocities alike.
  parameters.axis = coupling::DumpAxis::z;
  coupling::import_lammps_dumps(parameters, case_parameters(2), from, folder / "run_z");
  const base::Hdf5Reader turned(folder / "run_z" / "snapshots" / "rotation_0_0.h5");
  const std::vector<double> z = turned.read<double>("particles/position").values;
  EXPECT_DOUBLE_EQ(z[3], 1e-4);
  EXPECT_DOUBLE_EQ(z[4], 1e-4);
  EXPECT_DOUBLE_EQ(z[5], 5e-5);
  const std::vector<double> v = turned.read<double>("particles/velocity").values;
  EXPECT_DOUBLE_EQ(v[3], 0.1); // (0.1, 0.2, 0.3) in the dump
  EXPECT_DOUBLE_EQ(v[4], -0.3);
  EXPECT_DOUBLE_EQ(v[5], 0.2);
}

TEST(LammpsDump, ImportRefusesAnotherNumberOfClassesAndMissingDrumParameters)
{
  const fs::path folder = fresh_directory("refusals");
  const fs::path from = folder / "dumps";
  fs::create_directories(from);
  write(from / "a.dump", shuffled_block(1000, 0));
  std::string message = input_error_of([&] {
    coupling::import_lammps_dumps(drum_of_one_millimetre(), case_parameters(5), from,
                                  folder / "run");
  });
  EXPECT_NE(message.find("a.dump:1 (timestep 1000) holds 2 distinct diameters"), std::string::npos)
      << message;
  EXPECT_NE(message.find("Sample/Number of size classes = 5"), std::string::npos) << message;

  coupling::LammpsDumpParameters no_time_step = drum_of_one_millimetre();
  no_time_step.time_step = 0;
  message = input_error_of([&] {
    coupling::import_lammps_dumps(no_time_step, case_parameters(2), from, folder / "run");
  });
  EXPECT_NE(message.find("LAMMPS dump/Time step"), std::string::npos) << message;

  coupling::LammpsDumpParameters small_drum = drum_of_one_millimetre();
  small_drum.drum_diameter = 2e-4;
  message = input_error_of(
      [&] { coupling::import_lammps_dumps(small_drum, case_parameters(2), from, folder / "run"); });
  EXPECT_NE(message.find("lies outside the drum"), std::string::npos) << message;
}

namespace
{
  /// The rows of an observables.csv by step, every column.
  std::map<long, std::vector<double>> observable_rows(const fs::path &file)
  {
    std::ifstream in(file);
    std::map<long, std::vector<double>> rows;
    std::string line;
    std::getline(in, line); // the header
    while (std::getline(in, line))
      {
        std::vector<double> values;
        std::istringstream fields(line);
        for (std::string field; std::getline(fields, field, ',');)
          values.push_back(std::stod(field));
        rows[std::lround(values.at(0))] = values;
      }
    return rows;
  }

  /// One snapshot of this engine's run as LAMMPS dump text: the particles
  /// (ids from 1, every number to the last digit) and, with @p contacts,
  /// its pair contacts (the walls' ones a LIGGGHTS pair/gran/local lacks).
  void append_as_dumps(const base::Hdf5Reader &snapshot, std::ostream &particles,
                       std::ostream *contacts)
  {
    const long step = snapshot.read_attribute<std::int64_t>("/", "step");
    const std::vector<double> x = snapshot.read<double>("particles/position").values;
    const std::vector<double> v = snapshot.read<double>("particles/velocity").values;
    const std::vector<double> w = snapshot.read<double>("particles/angular_velocity").values;
    const std::vector<double> r = snapshot.read<double>("particles/radius").values;
    const std::vector<std::int64_t> k = snapshot.read<std::int64_t>("particles/size_class").values;
    particles << std::setprecision(17) << "ITEM: TIMESTEP\n"
              << step << "\nITEM: NUMBER OF ATOMS\n"
              << r.size() << '\n'
              << box() << "ITEM: ATOMS id type radius x y z vx vy vz omegax omegay omegaz\n";
    for (std::size_t i = 0; i < r.size(); ++i)
      {
        particles << i + 1 << ' ' << k[i] + 1 << ' ' << r[i];
        for (const std::vector<double> *values : {&x, &v, &w})
          for (int a = 0; a < 3; ++a)
            particles << ' ' << (*values)[3 * i + a];
        particles << '\n';
      }
    if (!contacts)
      return;
    const std::vector<std::int64_t> first = snapshot.read<std::int64_t>("contacts/first").values;
    const std::vector<std::int64_t> second = snapshot.read<std::int64_t>("contacts/second").values;
    const std::vector<double> force = snapshot.read<double>("contacts/force").values;
    std::ostringstream entries;
    entries << std::setprecision(17);
    std::size_t n_pairs = 0;
    for (std::size_t c = 0; c < first.size(); ++c)
      if (second[c] >= 0)
        {
          ++n_pairs;
          entries << first[c] + 1 << ' ' << second[c] + 1 << " 0 " << force[3 * c] << ' '
                  << force[3 * c + 1] << ' ' << force[3 * c + 2] << '\n';
        }
    *contacts << "ITEM: TIMESTEP\n"
              << step << "\nITEM: NUMBER OF ENTRIES\n"
              << n_pairs << '\n'
              << box() << "ITEM: ENTRIES c_pc[1] c_pc[2] c_pc[3] c_pc[4] c_pc[5] c_pc[6]\n"
              << entries.str();
  }
} // namespace

// A run of this engine written as dumps and imported gets the observables
// that the engine measured itself at those steps (its observables.csv, an
// independent record of the same particles): the free surface, beta, n+ and
// n-, zones A to C, the mixing and radial indices, to the last digits the
// file keeps; from the contact dumps where there are, from the overlaps
// where the dumps have no contacts. Zone D is fixed at the first dump (the
// engine fixed it at the rotation's start): it holds half the bed there.
// The dumps keep every digit, as the window of the free surface's fit is
// decided by the bins' edges: at 181,250 two columns lie at its edge.
TEST(LammpsDump, ImportedDumpsGetTheObservablesTheEngineMeasured)
{
  const fs::path stored = fs::path(SOURCE_DIR) / "tests" / "data" / "dem_alpha5_n1000_seed1";
  const nlohmann::json dem = nlohmann::json::parse(std::ifstream(stored / "summary.json"))["dem"];
  const fs::path folder = fresh_directory("observables");
  const fs::path from = folder / "dumps";
  fs::create_directories(from);
  std::ofstream particles(from / "particles.dump"), contacts(from / "contacts.dump");
  coupling::LammpsDumpParameters parameters;
  parameters.time_step = dem["time_step_s"];
  parameters.drum_diameter = dem["drum"]["diameter_m"];
  parameters.drum_length = dem["drum"]["length_m"];
  parameters.angular_velocity = dem["drum"]["angular_velocity_rad_per_s"];
  const double steps_per_rotation = dem["drum"]["period_s"].get<double>() / parameters.time_step;
  std::vector<long> steps;
  for (const std::string name : {"rotation_0_0", "rotation_0_1", "rotation_0_2", "rotation_0_3",
                                 "rotation_1_0", "rotation_1_1"})
    {
      const base::Hdf5Reader snapshot(stored / "snapshots" / (name + ".h5"));
      steps.push_back(snapshot.read_attribute<std::int64_t>("/", "step"));
      parameters.rotation_start_step = std::llround(
          steps.back() - snapshot.read_attribute<double>("/", "rotations") * steps_per_rotation);
      // The last two without contacts.
      append_as_dumps(snapshot, particles, steps.size() <= 4 ? &contacts : nullptr);
    }
  particles.close();
  contacts.close();

  const fs::path run = folder / "run";
  nlohmann::json case_parameters = {{"Sample", {{"Number of size classes", 5}}},
                                    {"Output", {{"Displacement lag", 0.0}}}};
  coupling::import_lammps_dumps(parameters, case_parameters, from, run);
  const auto engine = observable_rows(stored / "observables.csv");
  const auto imported = observable_rows(run / "observables.csv");
  ASSERT_EQ(imported.size(), steps.size());
  constexpr std::size_t zone_d = 12, n_columns = 21;
  for (const long step : steps)
    {
      ASSERT_TRUE(engine.count(step) && imported.count(step)) << step;
      const std::vector<double> &expected = engine.at(step), &measured = imported.at(step);
      ASSERT_EQ(measured.size(), n_columns);
      for (std::size_t c = 1; c < n_columns; ++c)
        {
          if (c == zone_d)
            continue;
          EXPECT_NEAR(measured[c], expected[c], 1e-8 * std::max(1.0, std::abs(expected[c])))
              << "step " << step << ", column " << c;
        }
    }
  // Half the bed, give or take the particle at the median distance (1 / N).
  EXPECT_NEAR(imported.at(steps.front())[zone_d], 0.5, 1.0 / 1000 + 1e-12);

  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(run / "summary.json"));
  EXPECT_EQ(summary["dem"]["observables"]["samples"], 6);
  EXPECT_EQ(summary["dem"]["observables"]["last"]["zone_A_share"], imported.at(steps.back())[9]);
}
