#pragma once

// run_case as a separate process, for the tests of whole runs: its exit
// status and everything it printed.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

namespace test_support
{
  struct Result
  {
    int status;
    std::string output; ///< stdout and stderr together
  };

  /// Runs the shell command @p command (its stderr with its stdout): its
  /// exit status (-1 where it did not exit, as on a signal) and its output.
  inline Result run_shell(const std::string &command)
  {
    FILE *pipe = ::popen((command + " 2>&1").c_str(), "r");
    std::string output;
    char buffer[4096];
    while (std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe))
      output.append(buffer, n);
    const int status = ::pclose(pipe);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
  }

  /// Runs RUN_CASE_EXECUTABLE with @p arguments (shell words) in
  /// @p directory, under @p launcher (for example mpirun) if one is given.
  inline Result run_case(const std::string &arguments, const std::filesystem::path &directory,
                         const std::string &launcher = "")
  {
    return run_shell("cd '" + directory.string() + "' && " + launcher +
                     " '" RUN_CASE_EXECUTABLE "' " + arguments);
  }

  /// Expects a refusal of bad input: exit status 2, run_case's error line,
  /// and every one of @p message_parts in what it printed.
  inline void expect_refused(const Result &result, const std::vector<std::string> &message_parts)
  {
    EXPECT_EQ(result.status, 2) << result.output;
    EXPECT_NE(result.output.find("run_case: error: "), std::string::npos) << result.output;
    for (const auto &part : message_parts)
      EXPECT_NE(result.output.find(part), std::string::npos)
          << "missing '" << part << "' in: " << result.output;
  }

  /// An empty folder @p name under the system's temporary folder.
  inline std::filesystem::path fresh_directory(const std::string &name)
  {
    const std::filesystem::path directory = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(directory);
    std::filesystem::create_directories(directory);
    return directory;
  }

  /// Every file under @p folder (but those under @p except) by its path
  /// relative to @p folder, with its bytes: what a run that must write
  /// nothing there leaves as it was.
  inline std::map<std::string, std::string> contents_of(const std::filesystem::path &folder,
                                                        const std::filesystem::path &except = {})
  {
    std::map<std::string, std::string> files;
    if (!std::filesystem::is_directory(folder))
      return files;
    for (auto entry = std::filesystem::recursive_directory_iterator(folder);
         entry != std::filesystem::recursive_directory_iterator(); ++entry)
      {
        if (!except.empty() && entry->path() == except)
          {
            entry.disable_recursion_pending();
            continue;
          }
        if (!entry->is_regular_file())
          continue;
        std::ifstream in(entry->path(), std::ios::binary);
        std::stringstream bytes;
        bytes << in.rdbuf();
        files[std::filesystem::relative(entry->path(), folder).string()] = bytes.str();
      }
    return files;
  }

  inline nlohmann::json read_json(const std::filesystem::path &path)
  {
    std::ifstream in(path);
    return nlohmann::json::parse(in);
  }
} // namespace test_support
