#include <base/hdf5_file.h>

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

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
    base::Hdf5Writer writer(path);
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

  const base::Hdf5Reader reader(path);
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
    base::Hdf5Writer abandoned(path);
    abandoned.write("particles/position", std::vector<double>{9});
  }
  EXPECT_EQ(base::Hdf5Reader(path).read<double>("particles/position").values.back(), 5.5);

  write_example(path, 2.0);
  EXPECT_EQ(base::Hdf5Reader(path).read<double>("particles/position").values.back(), 11.0);
  EXPECT_EQ(std::distance(fs::directory_iterator(path.parent_path()), fs::directory_iterator()), 1);
}

TEST(Hdf5File, ErrorsNameTheFileAndTheObject)
{
  const fs::path path = fresh_file("errors");
  write_example(path, 1.0);
  const base::Hdf5Reader reader(path);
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
      base::Hdf5Writer(path.parent_path() / "x.h5").write("a", std::vector<double>{1, 2}, {3}),
      std::invalid_argument);
}

TEST(Hdf5File, TruncatedOrMissingFileIsRefused)
{
  const fs::path path = fresh_file("truncated");
  write_example(path, 1.0);
  fs::resize_file(path, fs::file_size(path) / 2);
  EXPECT_THROW(base::Hdf5Reader{path}, std::runtime_error);
  EXPECT_THROW(base::Hdf5Reader{path.parent_path() / "none.h5"}, std::runtime_error);
}

// The checksum the writer computes from the values it was given is the one
// the reader computes from the file, small, empty and deflated datasets
// alike; a single flipped bit of a stored value changes it.
TEST(Hdf5File, TheReadersChecksumIsTheWritersAndAFlippedBitChangesIt)
{
  const fs::path path = fresh_file("checksum");
  std::uint64_t written = 0;
  const double marker = 0.123456789012345;
  {
    base::Hdf5Writer writer(path);
    writer.write("particles/position", std::vector<double>{0, 1, 2, 3, 4, marker}, {2, 3});
    writer.write("particles/id", std::vector<std::int64_t>{7, -8});
    writer.write("contacts/point", std::vector<double>{}, {0, 3});
    std::vector<double> field(5000);
    for (std::size_t i = 0; i < field.size(); ++i)
      field[i] = i % 7 == 0 ? 1.0 / (1 + i) : 0.0;
    writer.write("fields/density", field, {50, 100});
    writer.write_attribute("/", "format", std::string("test"));
    written = writer.checksum();
    writer.commit();
  }
  EXPECT_EQ(base::Hdf5Reader(path).checksum(), written);

  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::size_t at = bytes.find(std::string(reinterpret_cast<const char *>(&marker), 8));
  ASSERT_NE(at, std::string::npos);
  bytes[at] = static_cast<char>(bytes[at] ^ 1);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  const base::Hdf5Reader flipped(path);
  EXPECT_NE(flipped.read<double>("particles/position").values.back(), marker);
  EXPECT_NE(flipped.checksum(), written);
}
