#include <base/atomic_file.h>
#include <tests/support/scratch_files.h>

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace
{
  namespace fs = std::filesystem;

  using testing_support::read_file;
  using testing_support::fresh_directory;
} // namespace

TEST(AtomicFile, ReplacesTheFileOnlyOnCommit)
{
  const fs::path path = fresh_directory("atomic_commit") / "data.txt";
  std::ofstream(path) << "old";

  base::AtomicFile file(path);
  std::ofstream(file.temporary_path()) << "new";
  EXPECT_EQ(read_file(path), "old");
  file.commit();
  EXPECT_EQ(read_file(path), "new");
  EXPECT_FALSE(fs::exists(file.temporary_path()));
}

TEST(AtomicFile, WithoutCommitLeavesTheOldFileAndRemovesTheTemporary)
{
  const fs::path path = fresh_directory("atomic_abandon") / "data.txt";
  std::ofstream(path) << "old";
  fs::path temporary;
  {
    base::AtomicFile file(path);
    temporary = file.temporary_path();
    std::ofstream(temporary) << "half-writ";
  }
  EXPECT_EQ(read_file(path), "old");
  EXPECT_FALSE(fs::exists(temporary));
}

TEST(AtomicFile, TextWriterThatThrowsLeavesTheOldFile)
{
  const fs::path path = fresh_directory("atomic_throw") / "summary.json";
  base::write_text_file_atomically(path, [](std::ostream &out) { out << "first"; });
  EXPECT_EQ(read_file(path), "first");
  EXPECT_THROW(base::write_text_file_atomically(path,
                                                [](std::ostream &out) {
                                                  out << "sec";
                                                  throw std::runtime_error("died");
                                                }),
               std::runtime_error);
  EXPECT_EQ(read_file(path), "first");
  EXPECT_EQ(std::distance(fs::directory_iterator(path.parent_path()), fs::directory_iterator()), 1);
}

TEST(AtomicFile, UnwritableFolderIsReported)
{
  const fs::path blocker = fresh_directory("atomic_unwritable") / "a_file";
  std::ofstream(blocker) << "x";
  EXPECT_THROW(base::write_text_file_atomically(blocker / "inside.txt",
                                                [](std::ostream &out) { out << "x"; }),
               std::runtime_error);
}
