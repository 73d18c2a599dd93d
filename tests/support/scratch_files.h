#pragma once
// Files for the unit tests that write them: an empty folder of their own
// under the system's temporary folder, a file's whole text, a line in it.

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

  /// The number of the first line of @p path that holds @p needle, -1 if none.
  inline int line_holding(const std::filesystem::path &path, const std::string &needle)
  {
    std::istringstream text(read_file(path));
    std::string line;
    for (int number = 1; std::getline(text, line); ++number)
      if (line.find(needle) != std::string::npos)
        return number;
    return -1;
  }
} // namespace testing_support
