// compare_runs: how one run's zone D share and radial segregation index
// follow another's, by the measures of run_case's comparison stage
// (coupling::compare_share_series, docs/fit.md). Its use is the question the
// comparison stage cannot answer alone: how far apart two DEM runs of the
// same drum with different random seeds are, which is the nearest any model
// can be asked to come to one of them.
//
//   compare_runs REFERENCE OTHER
//
// Each argument is a run folder (its observables.csv is read) or a series
// file: a DEM's observables.csv, a fit run's comparison/*.csv, or a
// continuum's zone_shares.csv. The measures, as JSON on standard output,
// take REFERENCE as the DEM.

#include <coupling/comparison_stage.h>
#include <coupling/exit_status.h>

#include <filesystem>
#include <iostream>
#include <string>

namespace
{
  std::filesystem::path series_file(const std::filesystem::path &argument)
  {
    return std::filesystem::is_directory(argument) ? argument / "observables.csv" : argument;
  }
} // namespace

namespace
{
  const char *const usage =
      "usage: compare_runs REFERENCE OTHER\n"
      "\n"
      "How OTHER's zone D share and radial segregation index follow REFERENCE's, by the\n"
      "measures of run_case's comparison stage, as JSON on standard output. Each argument\n"
      "is a run folder (its observables.csv is read) or a series file: a DEM's\n"
      "observables.csv, a fit run's comparison/*.csv, or a continuum's zone_shares.csv.\n"
      "\n"
      "exit status: 0 done; 2 bad input (a missing file or column, a cell that is not a\n"
      "number, a truncated row).\n";
} // namespace

int main(int argc, char **argv)
{
  if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h"))
    {
      std::cout << usage;
      return coupling::success;
    }
  if (argc != 3)
    {
      std::cerr << usage;
      return coupling::bad_input;
    }
  try
    {
      const auto reference = coupling::read_share_series(series_file(argv[1]));
      const auto other = coupling::read_share_series(series_file(argv[2]));
      std::cout << coupling::compare_share_series(reference, other).dump(2) << '\n';
      return coupling::success;
    }
  catch (const std::exception &error)
    {
      std::cerr << "compare_runs: " << error.what() << '\n';
      return coupling::bad_input;
    }
}
