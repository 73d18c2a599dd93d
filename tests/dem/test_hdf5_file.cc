#include <dem/hdf5_file.h>

#include <gtest/gtest.h>

#include <fstream>

namespace
{
  namespace fs = std::filesystem;

  fs::path fresh_file(const std::string &name)
  {
    const fs::path directory = fs::temp_directory_path() / ("drum_test_hdf5_" + name);
    fs::remove_all(directory);
    fs::create_directories(directory);
    return directory / "data.h5";
  }

  void write_example(const fs::path &path, double scale)
  {
    dem::Hdf5Writer writer(path);
    writer.write("particles/position", std::vector<double>{0, 1, 2, 3, 4, 5.5 * scale}, {2, 3});
    writer.write("particles/id", std::vector<std::int64_t>{7, -8});
    writer.write_attribute("/", "format", std::string("drum checkpoint"));
    writer.write_attribute("/", "version", std::int64_t(3));
    writer.write_attribute("particles/position", "unit_scale", 1e-6 * scale);
    writer.commit();
  }
} // namespace

TEST(Hdf5File, DatasetsAndAttributesRoundTripExactly)
{
  const fs::path path = fresh_file("roundtrip");
  write_example(path, 1.0);

  const dem::Hdf5Reader reader(path);
  const auto position = reader.read<double>("particles/position");
  EXPECT_EQ(position.shape, (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(position.values, (std::vector<double>{0, 1, 2, 3, 4, 5.5}));
  EXPECT_EQ(reader.read<std::int64_t>("particles/id").values, (std::vector<std::int64_t>{7, -8}));
  EXPECT_EQ(reader.read_attribute<std::string>("/", "format"), "drum checkpoint");
  EXPECT_EQ(reader.read_attribute<std::int64_t>("/", "version"), 3);
  EXPECT_EQ(reader.read_attribute<double>("particles/position", "unit_scale"), 1e-6);
  EXPECT_TRUE(reader.exists("particles/id"));
  EXPECT_FALSE(reader.exists("particles/velocity"));
  EXPECT_FALSE(reader.exists("contacts/history"));
}

TEST(Hdf5File, CommitReplacesAndAbandonedWriterLeavesTheOldFile)
{
  const fs::path path = fresh_file("replace");
  write_example(path, 1.0);
  {
    dem::Hdf5Writer abandoned(path);
    abandoned.write("particles/position", std::vector<double>{9});
  }
  EXPECT_EQ(dem::Hdf5Reader(path).read<double>("particles/position").values.back(), 5.5);

  write_example(path, 2.0);
  EXPECT_EQ(dem::Hdf5Reader(path).read<double>("particles/position").values.back(), 11.0);
  EXPECT_EQ(std::distance(fs::directory_iterator(path.parent_path()), fs::directory_iterator()), 1);
}

TEST(Hdf5File, ErrorsNameTheFileAndTheObject)
{
  const fs::path path = fresh_file("errors");
  write_example(path, 1.0);
  const dem::Hdf5Reader reader(path);
  try
    {
      reader.read<double>("particles/velocity");
      FAIL() << "reading a missing dataset must throw";
    }
  catch (const std::runtime_error &error)
    {
      EXPECT_NE(std::string(error.what()).find("data.h5:particles/velocity"), std::string::npos)
          << error.what();
    }
  EXPECT_THROW(reader.read<double>("particles/id"), std::runtime_error);
  EXPECT_THROW(reader.read_attribute<double>("/", "format"), std::runtime_error);
  EXPECT_THROW(reader.read_attribute<double>("/", "missing"), std::runtime_error);
  EXPECT_THROW(
      dem::Hdf5Writer(path.parent_path() / "x.h5").write("a", std::vector<double>{1, 2}, {3}),
      std::invalid_argument);
}

TEST(Hdf5File, TruncatedOrMissingFileIsRefused)
{
  const fs::path path = fresh_file("truncated");
  write_example(path, 1.0);
  fs::resize_file(path, fs::file_size(path) / 2);
  EXPECT_THROW(dem::Hdf5Reader{path}, std::runtime_error);
  EXPECT_THROW(dem::Hdf5Reader{path.parent_path() / "none.h5"}, std::runtime_error);
}
