#pragma once
// Files for the unit tests that write them: an empty folder of their own
// under the system's temporary folder, and a file's whole text.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace testing_support
{
  /// An empty folder drum_test_@p name under the temporary folder.
  inline std::filesystem::path fresh_directory(const std::string &name)
  {
    const std::filesystem::path directory =
        std::filesystem::temp_directory_path() / ("drum_test_" + name);
    std::filesystem::remove_all(directory);
    std::filesystem::create_directories(directory);
    return directory;
  }

  inline std::string read_file(const std::filesystem::path &path)
  {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }
} // namespace testing_support
