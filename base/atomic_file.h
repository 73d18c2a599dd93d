#pragma once

#include <filesystem>
#include <functional>
#include <ostream>

namespace base
{
  /// A file that appears under its final name only when it is complete.
  ///
  /// It is written under a temporary name in the same folder and renamed on
  /// commit(); rename() within one file system is atomic on POSIX, so a reader
  /// (or a run killed half-way) sees either the old file or the new one, never
  /// a half-written one. Destroyed without commit(), it removes the temporary
  /// and leaves whatever stood at the final path untouched.
  class AtomicFile
  {
  public:
    explicit AtomicFile(std::filesystem::path final_path);
    ~AtomicFile();

    AtomicFile(const AtomicFile &) = delete;
    AtomicFile &operator=(const AtomicFile &) = delete;

    const std::filesystem::path &temporary_path() const { return temporary; }
    const std::filesystem::path &final_path() const { return destination; }

    /// Moves the temporary file to the final path. Throws std::runtime_error
    /// naming both paths if that fails.
    void commit();

  private:
    std::filesystem::path destination;
    std::filesystem::path temporary;
    bool committed = false;
  };

  /// Writes what @p write puts into the stream to @p path, atomically.
  void write_text_file_atomically(const std::filesystem::path &path,
                                  const std::function<void(std::ostream &)> &write);
} // namespace base
