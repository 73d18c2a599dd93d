#pragma once

// run_case as a separate process, for the tests of whole runs: its exit
// status and everything it printed.

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/wait.h>

namespace test_support
{
  struct Result
  {
    int status;
    std::string output; ///< stdout and stderr together
  };

  /// Runs RUN_CASE_EXECUTABLE with @p arguments (shell words) in
  /// @p directory, under @p launcher (for example mpirun) if one is given.
  inline Result run_case(const std::string &arguments, const std::filesystem::path &directory,
                         const std::string &launcher = "")
  {
    const std::string command = "cd '" + directory.string() + "' && " + launcher +
                                " '" RUN_CASE_EXECUTABLE "' " + arguments + " 2>&1";
    FILE *pipe = ::popen(command.c_str(), "r");
    std::string output;
    char buffer[4096];
    while (std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe))
      output.append(buffer, n);
    const int status = ::pclose(pipe);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
  }

  /// An empty folder @p name under the system's temporary folder.
  inline std::filesystem::path fresh_directory(const std::string &name)
  {
    const std::filesystem::path directory = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(directory);
    std::filesystem::create_directories(directory);
    return directory;
  }

  inline nlohmann::json read_json(const std::filesystem::path &path)
  {
    std::ifstream in(path);
    return nlohmann::json::parse(in);
  }
} // namespace test_support
