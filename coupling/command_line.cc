#include <coupling/command_line.h>

#include <base/input_error.h>

#include <type_traits>

namespace coupling
{
  std::string usage()
  {
    return R"(usage: run_case CASE_DIR [options]

Runs the rotating-drum segregation pipeline of the case in CASE_DIR
(CASE_DIR/case.prm): DEM of the particles, coarse-graining of their fields,
fit of the continuum advection-segregation-diffusion model, its solution on a
deal.II mesh of the bed, and the comparison with the particles.

modes (--mode):
  full   every stage (default)
  dem    the particle simulation and its observables only
  fit    every stage after the DEM, from the stored DEM output given by --from
  continuum
         the continuum model alone: from the case with Continuum/Kinematics =
         flowing layer, or from the fields of the run given by --from

options:
  --mode full|dem|fit|continuum
                            which stages to run (default full)
  --preset NAME             apply CASE_DIR/presets/NAME.prm after case.prm
                            (ci: the test suite's; quick: under 10 minutes;
                            paper: the seed's numbers)
  --set "Section/Name=value"
                            override one parameter; may be repeated; applied
                            after the preset, in the order given
  --from DIR                stored DEM output to start from (with --mode fit
                            or continuum); DIR itself is only read
  --output DIR              output folder (default: with --from DIR,
                            DIR/fit_run or DIR/continuum_run; else
                            Output/Directory, or output/<case folder name>);
                            never the folder of --from
  --resume                  continue from the checkpoint in the output folder
  --overwrite               replace the run that the output folder holds (its
                            files are removed first); without it, a new run in
                            the folder of another is refused
  --max-wall-time SECONDS   write a checkpoint and stop (exit status 4) once
                            this much wall time has passed; go on with --resume
                            (SIGTERM and SIGINT do the same at the next output)
  --threads N               OpenMP threads (default: OMP_NUM_THREADS, or all cores)
  --validate                check the case, preset and overrides, print the
                            resolved parameters, and exit without running
  --print-parameters        print every parameter with its default, unit,
                            allowed range and meaning (Markdown), and exit
  --quiet                   no progress output
  --help                    this text

exit status: 0 done; 2 bad input or a refused set-up; 3 a blow-up detected
during the run; 4 stopped at the wall-time limit, or by SIGTERM or SIGINT,
with a checkpoint; 1 any other failure (a file system or library error).
)";
  }

  namespace
  {
    /// The value after option @p index, or an error naming the option. An
    /// empty value (--output "", a variable that was not set) means none of
    /// them, and would otherwise fall back to a default folder unnoticed.
    const std::string &value_of(const std::vector<std::string> &arguments, std::size_t &index)
    {
      if (index + 1 >= arguments.size())
        throw base::InputError("option " + arguments[index] + " needs a value");
      if (arguments[index + 1].empty())
        throw base::InputError("option " + arguments[index] + " needs a value, not an empty one");
      return arguments[++index];
    }

    /// @p text as a positive number (whole if @p T is), or an error naming
    /// @p option and what it expects.
    template <typename T>
    T parse_positive(const std::string &text, const std::string &option,
                     const std::string &expected)
    {
      std::size_t used = 0;
      T value = 0;
      try
        {
          value = std::is_integral_v<T> ? T(std::stoi(text, &used)) : T(std::stod(text, &used));
        }
      catch (const std::exception &)
        {
          used = 0;
        }
      if (used != text.size() || !(value > 0))
        throw base::InputError(option + " " + text + ": expected " + expected);
      return value;
    }
  } // namespace

  CommandLine parse_command_line(const std::vector<std::string> &arguments)
  {
    CommandLine line;
    for (std::size_t i = 0; i < arguments.size(); ++i)
      {
        const std::string &argument = arguments[i];
        if (argument == "--help" || argument == "-h")
          line.help = true;
        else if (argument == "--print-parameters")
          line.print_parameters = true;
        else if (argument == "--validate")
          line.validate_only = true;
        else if (argument == "--resume")
          line.resume = true;
        else if (argument == "--overwrite")
          line.overwrite = true;
        else if (argument == "--quiet")
          line.quiet = true;
        else if (argument == "--mode")
          line.mode = base::parse_enum(mode_names, value_of(arguments, i), "--mode");
        else if (argument == "--preset")
          line.preset = value_of(arguments, i);
        else if (argument == "--set")
          line.overrides.push_back(value_of(arguments, i));
        else if (argument == "--from")
          line.from_directory = value_of(arguments, i);
        else if (argument == "--output")
          line.output_directory = value_of(arguments, i);
        else if (argument == "--max-wall-time")
          line.max_wall_time = parse_positive<double>(value_of(arguments, i), argument,
                                                      "a number of seconds above 0");
        else if (argument == "--threads")
          line.threads =
              parse_positive<int>(value_of(arguments, i), argument, "a whole number of at least 1");
        else if (!argument.empty() && argument[0] == '-')
          throw base::InputError("unknown option " + argument + " (see run_case --help)");
        else if (line.case_directory.empty())
          line.case_directory = argument;
        else
          throw base::InputError("a second case folder " + argument + " after " +
                                 line.case_directory + " (one case per run)");
      }

    if (line.help || line.print_parameters)
      return line;
    if (line.case_directory.empty())
      throw base::InputError("no case folder given (see run_case --help)");
    if (line.mode == Mode::fit && line.from_directory.empty())
      throw base::InputError("--mode fit needs --from DIR, the stored DEM output to fit");
    if (line.mode != Mode::fit && line.mode != Mode::continuum && !line.from_directory.empty())
      throw base::InputError("--from is read only with --mode fit or --mode continuum");
    if (line.resume && line.overwrite)
      throw base::InputError("--resume continues the run in the output folder, --overwrite "
                             "replaces it: give one of them");
    return line;
  }
} // namespace coupling
