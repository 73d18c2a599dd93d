#include <base/physical_constants.h>
#include <coupling/pipeline.h>

#include <coupling/case_parameters.h>
#include <coupling/coarse_graining_io.h>
#include <coupling/coarse_graining_stage.h>
#include <coupling/command_line.h>
#include <coupling/comparison_stage.h>
#include <coupling/dem_stage.h>
#include <coupling/exit_status.h>
#include <coupling/fit_stage.h>
#include <coupling/lammps_dump.h>

#include <continuum/library_versions.h>

#include <base/atomic_file.h>
#include <base/input_error.h>
#include <deal.II/base/mpi.h>
#include <dem/drum_run.h>
#include <dem/drum_setup.h>
#include <dem/stability.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <functional>
#include <iomanip>
#include <map>
#include <optional>
#include <sstream>

#include <omp.h>
#include <signal.h>

namespace coupling
{
  namespace
  {
    namespace fs = std::filesystem;

    /// The presets a case folder offers: the names of presets/*.prm.
    std::vector<std::string> available_presets(const fs::path &case_directory)
    {
      std::vector<std::string> names;
      const fs::path folder = case_directory / "presets";
      if (fs::is_directory(folder))
        for (const auto &file : fs::directory_iterator(folder))
          if (file.path().extension() == ".prm")
            names.push_back(file.path().stem().string());
      std::sort(names.begin(), names.end());
      return names;
    }

    /// Reads case.prm, then the preset, then the overrides, and checks the result.
    void load_case(const CommandLine &line, CaseParameters &parameters)
    {
      const fs::path case_directory(line.case_directory);
      if (!fs::is_directory(case_directory))
        throw base::InputError("case folder " + line.case_directory + " does not exist");
      const fs::path case_file = case_directory / "case.prm";
      if (!fs::is_regular_file(case_file))
        throw base::InputError("case folder " + line.case_directory + " has no case.prm");
      // A case file that sets nothing (empty, or cut off) would run the
      // defaults without a word: refused.
      if (parameters.parse_file(case_file) == 0)
        throw base::InputError(case_file.string() +
                               " sets no parameter (it is empty or holds only comments): a case "
                               "needs its parameters, for example Sample/Number of particles; see "
                               "cases/drum_alpha5/case.prm");

      if (!line.preset.empty())
        {
          const fs::path preset_file = case_directory / "presets" / (line.preset + ".prm");
          if (!fs::is_regular_file(preset_file))
            {
              std::string offered;
              for (const auto &name : available_presets(case_directory))
                offered += (offered.empty() ? "" : ", ") + name;
              throw base::InputError(
                  "unknown preset " + line.preset + " of case " + line.case_directory + " (no " +
                  preset_file.string() +
                  "); this case offers: " + (offered.empty() ? "none" : offered));
            }
          parameters.parse_file(preset_file);
        }

      for (const auto &assignment : line.overrides)
        parameters.parse_override(assignment);
      parameters.validate();
      // A time step above a refusing stability limit is bad input too, so
      // that --validate refuses it as the run would.
      dem::check_time_step(
          dem::time_step_limits(parameters.simulation.contact, parameters.sample.minimum_diameter,
                                parameters.simulation.density,
                                parameters.simulation.maximum_overlap),
          parameters.simulation.time_step, parameters.simulation.allow_unstable_time_step,
          parameters.simulation.allow_beyond_cluster_limits);
    }

    /// The DEM stage's own set-up, up to where it would start writing: the
    /// drum and its walls (a wall mesh file read), the stability limits, a
    /// periodic slice's length, the sample placed in the drum (one too small
    /// for it is refused), with the warnings the run prints. --validate runs
    /// it for the modes with a DEM stage, so that "valid" means the run starts.
    void check_dem_set_up(const CaseParameters &parameters)
    {
      struct SetUpAccepted
      {
      };
      dem::DrumRunControl control;
      control.on_set_up = [] { throw SetUpAccepted{}; };
      try
        {
          dem::run_drum(parameters.sample, parameters.drum, parameters.simulation,
                        parameters.observables, parameters.output.interval, control);
        }
      catch (const SetUpAccepted &)
        {
        }
    }

    std::string case_name(const CommandLine &line)
    {
      return fs::weakly_canonical(fs::path(line.case_directory)).filename().string();
    }

    /// The processes that mpirun started and this one's rank, from Open MPI's
    /// or MPICH's environment: known before MPI starts, which it does only
    /// for the continuum stage.
    struct Launch
    {
      long processes = 1, rank = 0;
    };

    Launch launch_by_mpirun()
    {
      auto variable = [](std::initializer_list<const char *> names) -> long {
        for (const char *name : names)
          if (const char *value = std::getenv(name))
            return std::atol(value);
        return -1;
      };
      Launch launch;
      launch.processes = std::max(variable({"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}), 1L);
      launch.rank = std::max(variable({"OMPI_COMM_WORLD_RANK", "PMI_RANK"}), 0L);
      return launch;
    }

    /// The folder of its own that a run --from DIR writes into unless told
    /// otherwise: DIR/fit_run or DIR/continuum_run (not DIR/fit or
    /// DIR/continuum, where a full run keeps its stages' files).
    fs::path folder_in_from(const CommandLine &line)
    {
      return fs::path(line.from_directory) / (base::to_string(mode_names, line.mode) + "_run");
    }

    /// The output folder: --output; else, for a run --from DIR, the folder
    /// of its own in DIR; else Output/Directory; else output/<case>.
    fs::path output_directory_of(const CommandLine &line, const CaseParameters &parameters)
    {
      if (!line.output_directory.empty())
        return line.output_directory;
      if (!line.from_directory.empty())
        return folder_in_from(line);
      if (!parameters.output.directory.empty())
        return parameters.output.directory;
      return fs::path("output") / case_name(line);
    }

    /// Refuses an output folder that is the folder of --from: the run would
    /// write its summary.json over the one it reads.
    void refuse_output_in_place_of_from(const CommandLine &line, const fs::path &output)
    {
      if (line.from_directory.empty())
        return;
      std::error_code error;
      if (!fs::exists(output) || !fs::equivalent(output, line.from_directory, error))
        return;
      throw base::InputError("the output folder " + output.string() + " is the folder of --from " +
                             line.from_directory +
                             ": the run would write over the results it reads; give another "
                             "--output, or none for " +
                             folder_in_from(line).string());
    }

    /// Creates the output folder and checks that files can be written in it,
    /// before anything else is written.
    void prepare_output_directory(const fs::path &directory, bool writes)
    {
      std::error_code error;
      fs::create_directories(directory, error);
      if (error || !fs::is_directory(directory))
        throw base::InputError("cannot create output folder " + directory.string() + ": " +
                               (error ? error.message() : "a file of that name exists"));
      if (!writes)
        return;
      base::AtomicFile probe(directory / ".write_test");
      if (!std::ofstream(probe.temporary_path()))
        throw base::InputError("output folder " + directory.string() + " is not writable");
    }

    /// The files and folders a run writes at the top of its output folder,
    /// those of every stage (docs/output_format.md): what --overwrite removes.
    /// The first five mark a folder as holding a run.
    const std::vector<std::string> &run_entries()
    {
      static const std::vector<std::string> entries = {"summary.json",
                                                       "parameters.prm",
                                                       "checkpoint.h5",
                                                       "particles.h5",
                                                       "dem_statistics.csv",
                                                       "sample_distribution.csv",
                                                       "observables.csv",
                                                       "trajectories.csv",
                                                       "forces_by_diameter.csv",
                                                       "stress_yy_profile.csv",
                                                       "stress_rr_profile.csv",
                                                       "velocity_fields.h5",
                                                       "particles.xdmf",
                                                       "snapshots",
                                                       "plots",
                                                       "fields",
                                                       "fit",
                                                       "continuum",
                                                       "comparison",
                                                       "without_segregation",
                                                       "imported_dem"};
      return entries;
    }
    constexpr std::size_t n_run_markers = 5;

    /// The file that shows that @p output holds a run, or empty.
    std::string run_marker_in(const fs::path &output)
    {
      for (std::size_t i = 0; i < n_run_markers; ++i)
        if (fs::exists(output / run_entries()[i]))
          return run_entries()[i];
      return "";
    }

    /// A new run does not mix its files with another run's, nor reads
    /// theirs: refused, unless --overwrite, where the folder holds one.
    /// --overwrite never removes the folder of --from.
    void refuse_occupied_output(const CommandLine &line, const fs::path &output)
    {
      if (line.overwrite && !line.from_directory.empty())
        {
          const fs::path from = fs::weakly_canonical(fs::absolute(line.from_directory));
          for (const std::string &entry : run_entries())
            {
              const fs::path removed = fs::weakly_canonical(fs::absolute(output / entry));
              const auto [end, ignored] =
                  std::mismatch(removed.begin(), removed.end(), from.begin(), from.end());
              if (end == removed.end())
                throw base::InputError("--overwrite would remove " + (output / entry).string() +
                                       ", which holds the folder of --from " + line.from_directory +
                                       "; give another --output");
            }
        }
      const std::string marker = run_marker_in(output);
      if (line.resume || line.overwrite || marker.empty())
        return;
      throw base::InputError("the output folder " + output.string() + " holds another run (" +
                             marker +
                             "); give another --output, --resume to continue that run, "
                             "or --overwrite to replace it");
    }

    /// Removes the files of the run in @p output (run_entries), nothing else,
    /// and the temporaries a killed run left.
    void remove_previous_run(const fs::path &output)
    {
      for (const std::string &entry : run_entries())
        fs::remove_all(output / entry);
      std::vector<fs::path> temporaries;
      for (const auto &entry : fs::directory_iterator(output))
        if (entry.path().filename().string().find(".tmp.") != std::string::npos)
          temporaries.push_back(entry.path());
      for (const fs::path &temporary : temporaries)
        fs::remove_all(temporary);
    }

    /// What identifies a run's checkpoint: every parameter but how often it
    /// is written, one "Section/Name = value" line each (the value as JSON),
    /// so that a refusal can name those that differ.
    std::string checkpoint_parameters(const CaseParameters &parameters)
    {
      nlohmann::json fingerprint = parameters.to_json();
      fingerprint["Output"].erase("Checkpoint interval");
      std::string lines;
      std::function<void(const nlohmann::json &, const std::string &)> add =
          [&](const nlohmann::json &node, const std::string &path) {
            if (!node.is_object())
              {
                lines += path + " = " + node.dump() + '\n';
                return;
              }
            for (const auto &[name, value] : node.items())
              add(value, path.empty() ? name : path + "/" + name);
          };
      add(fingerprint, "");
      return lines;
    }

    /// The signal that asked the run to stop (SIGTERM, SIGINT), or 0: set by
    /// the handler, read by the DEM stage at each output, where it writes a
    /// checkpoint and stops.
    volatile std::sig_atomic_t stop_signal = 0;

    void request_stop(int signal)
    {
      stop_signal = signal;
    }

    /// While it lives, SIGTERM and SIGINT set stop_signal instead of ending
    /// the process; then the handlers from before come back. A signal
    /// ignored at the start (SIGINT in a script's background job) stays so.
    class StopOnSignals
    {
    public:
      StopOnSignals()
      {
        stop_signal = 0;
        struct sigaction action = {};
        action.sa_handler = request_stop;
        sigemptyset(&action.sa_mask);
        action.sa_flags = SA_RESTART; // a write in progress goes on
        for (std::size_t i = 0; i < signals.size(); ++i)
          {
            sigaction(signals[i], nullptr, &previous[i]);
            if (previous[i].sa_handler != SIG_IGN)
              sigaction(signals[i], &action, nullptr);
          }
      }
      ~StopOnSignals()
      {
        for (std::size_t i = 0; i < signals.size(); ++i)
          sigaction(signals[i], &previous[i], nullptr);
      }
      StopOnSignals(const StopOnSignals &) = delete;
      StopOnSignals &operator=(const StopOnSignals &) = delete;

    private:
      static constexpr std::array<int, 2> signals = {{SIGTERM, SIGINT}};
      std::array<struct sigaction, 2> previous = {};
    };

    std::string utc_now()
    {
      const std::time_t now = std::time(nullptr);
      std::ostringstream text;
      text << std::put_time(std::gmtime(&now), "%Y-%m-%dT%H:%M:%SZ");
      return text.str();
    }

    /// The stages a mode runs, in order.
    std::vector<std::string> stages_of(Mode mode)
    {
      switch (mode)
        {
        case Mode::full:
          return {"dem", "coarse_graining", "fit", "continuum", "comparison"};
        case Mode::dem:
          return {"dem"};
        case Mode::fit:
          return {"coarse_graining", "fit", "continuum", "comparison"};
        case Mode::continuum:
          return {"continuum"};
        }
      return {};
    }

    /// Draws a stage's figures under <output>/plots/ with @p script of
    /// scripts/ (matplotlib). "done", or why not: a missing plotting tool
    /// leaves the data intact and the run successful.
    std::string draw_plots(const std::string &script, const fs::path &output, bool quiet,
                           std::ostream &err)
    {
      auto quoted = [](std::string text) {
        for (std::size_t at = 0; (at = text.find('\'', at)) != std::string::npos; at += 4)
          text.replace(at, 1, "'\\''");
        return "'" + text + "'";
      };
      const std::string path = std::string(DRUM_SCRIPTS) + "/" + script;
      const std::string command = "/usr/bin/python3 " + quoted(path) + " " +
                                  quoted(output.string()) + (quiet ? " 2>/dev/null" : "");
      if (std::system(command.c_str()) == 0)
        return "done";
      err << "run_case: warning: the plots were not drawn (" << path
          << " needs /usr/bin/python3 with numpy, matplotlib and h5py); the data is complete\n";
      return "failed: scripts/" + script + " needs /usr/bin/python3 with numpy, matplotlib, h5py";
    }

    /// The summary of the run whose DEM output the later stages work from:
    /// this run's, or that of the run in --from, which must have one.
    nlohmann::json dem_run_of(const CommandLine &line, const nlohmann::json &summary)
    {
      nlohmann::json dem_run = summary;
      if (!line.from_directory.empty())
        {
          const fs::path file = fs::path(line.from_directory) / "summary.json";
          std::ifstream in(file);
          if (!in)
            throw base::InputError("--from " + line.from_directory +
                                   ": no summary.json there; give the output folder of a run "
                                   "with the DEM stage, or a folder of LAMMPS/LIGGGHTS text "
                                   "dumps (files matching LAMMPS dump/File pattern)");
          try
            {
              dem_run = nlohmann::json::parse(in);
            }
          catch (const nlohmann::json::exception &error)
            {
              throw base::InputError(file.string() + ": not JSON (" + error.what() + ")");
            }
        }
      return dem_run;
    }

    /// The coarse-graining stage, of this run's DEM stage or of the run in
    /// --from (its summary.json says how it was made).
    nlohmann::json coarse_grain_dem_run(const CommandLine &line, const CaseParameters &parameters,
                                        const nlohmann::json &summary, const fs::path &output)
    {
      const fs::path dem_directory =
          line.from_directory.empty() ? output : fs::path(line.from_directory);
      const nlohmann::json dem_run = dem_run_of(line, summary);
      if (!dem_run.contains("dem") || !dem_run["dem"].contains("drum"))
        throw base::InputError((dem_directory / "summary.json").string() +
                               " has no finished DEM stage (no dem.drum)");
      return run_coarse_graining_stage(parameters.coarse_graining,
                                       parameters.observables.averaging_start, dem_run["dem"],
                                       dem_run["parameters"], dem_directory, output,
                                       base::ProgressReporter::style_for_stderr(line.quiet));
    }

    /// The drum and the size classes of the DEM behind a run's @p summary:
    /// its own DEM stage's, or those a run --from it recorded (dem_run), so
    /// that a run --from a fit run has the DEM's drum, not the case's
    /// (which may be of another number of particles); null where neither.
    nlohmann::json dem_drum_of(const nlohmann::json &summary)
    {
      for (const std::string key : {"dem", "dem_run"})
        if (summary.contains(key) && summary[key].contains("drum") &&
            summary[key].contains("size_classes"))
          {
            nlohmann::json dem = {{"drum", summary[key]["drum"]},
                                  {"size_classes", summary[key]["size_classes"]}};
            // The times its snapshots lie on: a DEM stage's outputs (not
            // imported dumps'), carried on by the runs --from it.
            const nlohmann::json::json_pointer interval("/parameters/Output/Interval");
            if (key == "dem" && !summary[key].contains("import") && summary.contains(interval))
              dem["output_interval_s"] = summary[interval];
            else if (summary[key].contains("output_interval_s"))
              dem["output_interval_s"] = summary[key]["output_interval_s"];
            return dem;
          }
      return nullptr;
    }

    /// What the DEM side gives the fit and the continuum: this run's or
    /// --from's DEM summary and coarse-grained fields when there are some,
    /// the case's drum and sample otherwise.
    ContinuumInputs continuum_inputs(const CommandLine &line, const CaseParameters &parameters,
                                     const nlohmann::json &summary, const fs::path &output)
    {
      ContinuumInputs inputs;
      const dem::DrumGeometry geometry = dem::drum_geometry(parameters.sample, parameters.drum);
      inputs.drum_radius = 0.5 * geometry.diameter;
      inputs.half_length = 0.5 * geometry.length;
      inputs.angular_velocity = geometry.angular_velocity;
      const dem::SizeClasses classes = dem::discrete_size_classes(parameters.sample);
      for (std::size_t k = 0; k < classes.diameter.size(); ++k)
        inputs.diameters.push_back(classes.representative(k));
      inputs.volume_shares.assign(inputs.diameters.size(), 1.0 / inputs.diameters.size());
      inputs.filling_degree = parameters.sample.filling_degree;
      inputs.bulk_density = base::bulk_solid_fraction * parameters.simulation.density;
      inputs.rotations = parameters.drum.rotations;

      const fs::path run = line.from_directory.empty() ? output : fs::path(line.from_directory);
      const nlohmann::json dem = dem_drum_of(dem_run_of(line, summary));
      if (!dem.is_null())
        {
          const nlohmann::json &drum = dem["drum"];
          inputs.drum_radius = 0.5 * drum.at("diameter_m").get<double>();
          inputs.half_length = 0.5 * drum.at("length_m").get<double>();
          inputs.angular_velocity = drum.at("angular_velocity_rad_per_s").get<double>();
          inputs.diameters = dem["size_classes"]["diameter_m"].get<std::vector<double>>();
          inputs.snapshot_time_grid = dem.value("output_interval_s", 0.0);
          inputs.volume_shares.assign(inputs.diameters.size(), 1.0 / inputs.diameters.size());
        }
      // This run's fields (full and fit modes), else --from's (continuum mode).
      for (const fs::path &folder : {output, run})
        if (inputs.cross_section.empty() && fs::exists(folder / "fields" / "cross_section.h5"))
          {
            inputs.cross_section = folder / "fields" / "cross_section.h5";
            if (fs::exists(folder / "fields" / "volume.h5"))
              inputs.volume = folder / "fields" / "volume.h5";
          }
      return inputs;
    }

    /// The inverse fit's section of @p summary where it ran, else null.
    const nlohmann::json *inverse_fit_in(const nlohmann::json &summary)
    {
      if (!summary.contains("fit") || !summary["fit"].contains("inverse") ||
          summary["fit"]["inverse"].contains("skipped"))
        return nullptr;
      return &summary["fit"]["inverse"];
    }

    /// MPI and PETSc, started only for the stages that need them (one
    /// process, one thread for deal.II's own tasks), finalised at exit.
    void start_mpi_and_petsc()
    {
      static int argc = 1;
      static char name[] = "run_case";
      static char *arguments[] = {name, nullptr};
      static char **argv = arguments;
      static const dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
    }

    /// The per-class closure's profile in the kinematic fit @p kinematic
    /// (fit.kinematic); empty where it was not fitted.
    std::vector<double> class_profile_in(const nlohmann::json &kinematic)
    {
      if (!kinematic.contains("class_segregation_lengths_m"))
        return {};
      return kinematic["class_segregation_lengths_m"].get<std::vector<double>>();
    }

    /// The continuum runs with S >= 0 only, the inverse fit starts from S > 0:
    /// a kinematic S below is a result of the DEM data that the continuum
    /// cannot use. Refused, saying what happened and which parameter lets
    /// the run go on without it.
    void refuse_negative_segregation_length(CoefficientSource coefficients, double s,
                                            const fs::path &output)
    {
      const bool inverse = coefficients == CoefficientSource::inverse_fit;
      // (A fit without data gives no number; the continuum then takes the case's.)
      if (coefficients == CoefficientSource::case_values || !std::isfinite(s) || s > 0 ||
          (s == 0 && !inverse))
        return;
      std::ostringstream text;
      text << "the kinematic fit gave a segregation length S = " << s
           << " m (fit.kinematic.segregation_length_m; its data in " << (output / "fit").string()
           << "): in these snapshots the large particles do not move towards the free surface "
              "relative to the small ones, and the continuum"
           << (inverse ? "'s inverse fit cannot start from S <= 0" : " cannot run with S < 0")
           << " (Continuum/Model coefficients = "
           << base::to_string(coefficient_source_names, coefficients)
           << "); set Continuum/Model coefficients = case to run with Continuum/Segregation "
              "coefficient instead, or fit a longer DEM run (Drum/Rotations)";
      throw base::InputError(text.str());
    }

    /// The kinematic fit, then (with Continuum/Model coefficients = inverse
    /// fit) the inverse fit from its S and A (the case's A where there is
    /// no positive kinematic one).
    nlohmann::json run_fit(const CommandLine &line, const CaseParameters &parameters,
                           const nlohmann::json &summary, const fs::path &output)
    {
      ContinuumInputs known = continuum_inputs(line, parameters, summary, output);
      FitInputs inputs;
      inputs.cross_section = known.cross_section;
      inputs.drum_radius = known.drum_radius;
      inputs.diameters = known.diameters;
      inputs.closure = parameters.continuum.closure;
      inputs.dem_directory = line.from_directory.empty() ? output : fs::path(line.from_directory);
      inputs.density =
          dem_run_of(line, summary)["parameters"].at("DEM").at("Density").get<double>();
      inputs.case_diffusion_coefficient = parameters.continuum.diffusion_coefficient;
      nlohmann::json fit = run_fit_stage(inputs, output);
      refuse_negative_segregation_length(parameters.continuum.coefficients,
                                         fit["kinematic"]["segregation_length_m"].get<double>(),
                                         output);
      if (parameters.continuum.coefficients == CoefficientSource::inverse_fit)
        {
          start_mpi_and_petsc();
          // From the kinematic A where there is one.
          const nlohmann::json &a = fit["kinematic"]["diffusion_coefficient"];
          known.fitted_class_profile = class_profile_in(fit["kinematic"]);
          fit["inverse"] = run_inverse_fit(
              parameters.continuum, known, fit["kinematic"]["segregation_length_m"].get<double>(),
              a.is_number() && a.get<double>() > 0 ? a.get<double>()
                                                   : parameters.continuum.diffusion_coefficient,
              base::ProgressReporter::style_for_stderr(line.quiet));
          // It starts from the kinematic values: its first misfit is theirs.
          if (fit["inverse"].contains("misfit_at_start"))
            fit["kinematic"]["misfit"] = fit["inverse"]["misfit_at_start"];
        }
      return fit;
    }

    /// The continuum stage, with the fitted S (and A) where the fit ran.
    nlohmann::json run_continuum(const CommandLine &line, const CaseParameters &parameters,
                                 const nlohmann::json &summary, const fs::path &output)
    {
      start_mpi_and_petsc();
      ContinuumInputs inputs = continuum_inputs(line, parameters, summary, output);
      if (const nlohmann::json *inverse = inverse_fit_in(summary))
        {
          inputs.fitted_segregation_length = (*inverse)["segregation_length_m"].get<double>();
          inputs.fitted_diffusion_coefficient = (*inverse)["diffusion_coefficient"].get<double>();
          inputs.fitted_class_profile = class_profile_in(summary["fit"]["kinematic"]);
          inputs.fitted_by = "inverse fit";
        }
      else if (summary.contains("fit"))
        {
          const nlohmann::json &kinematic = summary["fit"]["kinematic"];
          inputs.fitted_segregation_length = kinematic["segregation_length_m"].get<double>();
          inputs.fitted_class_profile = class_profile_in(kinematic);
          // A from a noisy line fit can come out negative: then the case's.
          const nlohmann::json &a = kinematic["diffusion_coefficient"];
          if (a.is_number() && a.get<double>() > 0)
            inputs.fitted_diffusion_coefficient = a.get<double>();
          inputs.fitted_by = "kinematic fit";
        }
      return run_continuum_stage(parameters.continuum, inputs, output,
                                 base::ProgressReporter::style_for_stderr(line.quiet));
    }

    /// The continuum's zone shares against the DEM's, from the particles and
    /// from the coarse-grained fields (like with like), beside the same
    /// continuum run with S = 0 (in without_segregation/).
    nlohmann::json run_comparison(const CommandLine &line, const CaseParameters &parameters,
                                  const nlohmann::json &summary, const fs::path &output)
    {
      const fs::path run = line.from_directory.empty() ? output : fs::path(line.from_directory);
      ShareSeries particles;
      try
        {
          particles = read_share_series(run / "observables.csv");
        }
      catch (const std::runtime_error &error)
        {
          // A run too short to have a series (a test's hundredth of a rotation,
          // dumps from before the rotation's start only).
          return {{"skipped", std::string("no DEM series to compare with: ") + error.what()}};
        }
      const ContinuumInputs inputs = continuum_inputs(line, parameters, summary, output);
      std::vector<double> snapshot_rotations;
      const ShareSeries fields =
          field_share_series(read_snapshot_fields(inputs.cross_section, &snapshot_rotations),
                             snapshot_rotations, inputs.diameters);
      // The same continuum but for S = 0, with the A the continuum ran with
      // (the inverse fit's, the kinematic fit's or the case's).
      ContinuumParameters without = parameters.continuum;
      without.coefficients = CoefficientSource::case_values;
      without.segregation_coefficient = 0;
      // With S = 0 every closure is the same; this one needs no profile.
      without.closure = continuum::SegregationClosure::polydisperse;
      without.diffusion_coefficient =
          summary.at("continuum").at("diffusion_coefficient").get<double>();
      const nlohmann::json reference =
          run_continuum_stage(without, inputs, output / "without_segregation",
                              base::ProgressReporter::style_for_stderr(line.quiet),
                              "Comparison: the continuum with S = 0");

      // The continuum starts at the first snapshot's N_r when it starts from
      // its concentrations.
      const double start = parameters.continuum.initial_mixture == InitialMixture::first_snapshot
                               ? snapshot_rotations.front()
                               : 0.0;
      auto continuum_series = [&](const fs::path &csv) {
        ShareSeries series = read_share_series(csv);
        for (double &rotations : series.rotations)
          rotations += start;
        return series;
      };
      const ShareSeries continuum = continuum_series(output / "continuum" / "zone_shares.csv");
      const ShareSeries without_segregation =
          continuum_series(output / "without_segregation" / "continuum" / "zone_shares.csv");

      // The DEM's series and the continuum's on one time axis, for the plot.
      fs::create_directories(output / "comparison");
      auto write = [&](const std::string &name, const ShareSeries &series) {
        base::write_text_file_atomically(output / "comparison" / name, [&](std::ostream &out) {
          out << "rotations,zone_D_share,radial_segregation_index\n" << std::setprecision(10);
          for (std::size_t i = 0; i < series.rotations.size(); ++i)
            out << series.rotations[i] << ',' << series.zone_d[i] << ',' << series.radial_index[i]
                << '\n';
        });
        return "comparison/" + name;
      };
      return {
          {"continuum", compare_share_series(particles, continuum)},
          {"without_segregation", compare_share_series(particles, without_segregation)},
          {"continuum_vs_dem_fields", compare_share_series(fields, continuum)},
          {"without_segregation_vs_dem_fields", compare_share_series(fields, without_segregation)},
          {"continuum_start_rotations", start},
          {"without_segregation_run", reference},
          {"files",
           {{"dem_particles", write("dem_particles.csv", particles)},
            {"dem_fields", write("dem_fields.csv", fields)},
            {"continuum", write("continuum.csv", continuum)},
            {"without_segregation", write("without_segregation.csv", without_segregation)}}}};
    }

    /// What the stages of a run share while it goes.
    struct RunContext
    {
      const CommandLine &line;
      const CaseParameters &parameters;
      const fs::path &output;
      nlohmann::json &summary;
      std::ostream &err;
      bool writes;                         ///< this process writes (the first of mpirun's)
      bool last_stage;                     ///< the stage that runs is the mode's last
      std::string fingerprint;             ///< the parameters that identify a checkpoint
      std::string default_fingerprint;     ///< the same at the defaults
      std::function<void()> begin_writing; ///< the earlier run's files go, parameters.prm comes
      std::function<void()> write_summary; ///< summary.json as it stands
    };

    /// How a stage ended: its entry in summary.json's "stages", and, where
    /// the run ends there, its exit status and what it says on stderr.
    struct StageOutcome
    {
      std::string status = "done";
      std::optional<int> stop;
      std::string message; ///< with stop
      std::string note;    ///< said unless --quiet
    };

    StageOutcome dem_stage(RunContext &run)
    {
      const CaseParameters &parameters = run.parameters;
      dem::DrumRunControl control;
      control.output_directory = run.output;
      control.progress_style = base::ProgressReporter::style_for_stderr(run.line.quiet);
      control.checkpoint_interval = parameters.output.checkpoint_interval;
      control.snapshots_per_rotation = parameters.output.snapshots_per_rotation;
      control.displacement_lag = parameters.output.displacement_lag;
      control.displacement_lags = parameters.output.displacement_lags;
      control.max_wall_time = run.line.max_wall_time;
      control.resume = run.line.resume;
      control.parameters = run.fingerprint;
      control.default_parameters = run.default_fingerprint;
      control.on_set_up = run.begin_writing;
      control.stop_signal = &stop_signal;
      {
        const StopOnSignals stop_on_signals;
        run.summary["dem"] = run_dem_stage(parameters, control);
      }
      const nlohmann::json &dem = run.summary["dem"];
      const std::string resume = " with a checkpoint in " +
                                 (run.output / "checkpoint.h5").string() + "; go on with --resume";
      if (dem.contains("stopped_by_signal"))
        {
          const std::string signal = dem["stopped_by_signal"];
          return {"stopped by " + signal, wall_time_limit, "stopped by " + signal + resume, ""};
        }
      if (dem.contains("stopped_at_wall_time"))
        return {"stopped at the wall-time limit", wall_time_limit,
                "stopped at --max-wall-time" + resume, ""};
      if (dem.contains("blow_up"))
        return {"blow-up", blow_up,
                "blow-up in the DEM stage: " + dem["blow_up"].get<std::string>(), ""};
      run.summary["stages"]["dem"] = "done";
      // A signal after the last output: the DEM is done; the stages after it
      // do not start, and the process ends as the signal says.
      if (stop_signal != 0 && !run.last_stage)
        {
          run.write_summary();
          std::raise(stop_signal);
        }
      // The figures read the DEM's summary (the drum, zone D's radius).
      run.write_summary();
      run.summary["plots"] = draw_plots("plot_drum.py", run.output, run.line.quiet, run.err);
      return {};
    }

    StageOutcome coarse_graining_stage(RunContext &run)
    {
      run.summary["coarse_graining"] =
          coarse_grain_dem_run(run.line, run.parameters, run.summary, run.output);
      run.summary["coarse_graining"]["plots"] =
          draw_plots("plot_fields.py", run.output, run.line.quiet, run.err);
      return {};
    }

    StageOutcome fit_stage(RunContext &run)
    {
      run.summary["fit"] = run_fit(run.line, run.parameters, run.summary, run.output);
      run.summary["fit"]["plots"] = draw_plots("plot_fit.py", run.output, run.line.quiet, run.err);
      return {};
    }

    StageOutcome continuum_stage(RunContext &run)
    {
      run.summary["continuum"] = run_continuum(run.line, run.parameters, run.summary, run.output);
      const nlohmann::json &result = run.summary["continuum"];
      if (!result.contains("convergence_failure"))
        return {};
      return {"convergence failure", blow_up,
              run.writes ? "the continuum stage failed: " +
                               result["convergence_failure"].get<std::string>()
                         : std::string(),
              ""};
    }

    StageOutcome comparison_stage(RunContext &run)
    {
      run.summary["comparison"] = run_comparison(run.line, run.parameters, run.summary, run.output);
      nlohmann::json &result = run.summary["comparison"];
      if (result.contains("skipped"))
        return {"skipped", std::nullopt, "",
                "comparison skipped: " + result["skipped"].get<std::string>()};
      result["plots"] = draw_plots("plot_comparison.py", run.output, run.line.quiet, run.err);
      return {};
    }

    /// Every stage by the name stages_of gives it.
    StageOutcome run_stage(const std::string &stage, RunContext &run)
    {
      static const std::map<std::string, StageOutcome (*)(RunContext &)> stages = {
          {"dem", dem_stage},
          {"coarse_graining", coarse_graining_stage},
          {"fit", fit_stage},
          {"continuum", continuum_stage},
          {"comparison", comparison_stage}};
      const auto found = stages.find(stage);
      if (found == stages.end())
        return {"not available in this version", std::nullopt, "",
                "stage '" + stage + "' is not available in this version yet"};
      return found->second(run);
    }

    /// Whether @p output holds a run of this mode whose stages are all done
    /// (or skipped): --resume leaves such a run as it is (its checkpoint is
    /// the end's, and resuming from it would write the summary of a run of
    /// no steps over the run's own).
    bool finished_run_in(const fs::path &output, Mode mode)
    {
      if (!fs::exists(output / "summary.json"))
        return false;
      nlohmann::json previous;
      try
        {
          std::ifstream in(output / "summary.json");
          previous = nlohmann::json::parse(in);
        }
      catch (const nlohmann::json::exception &)
        {
        }
      bool finished = previous.is_object() && previous.contains("stages") &&
                      previous.value("mode", std::string()) == base::to_string(mode_names, mode);
      for (const auto &stage : stages_of(mode))
        finished = finished && previous["stages"].contains(stage) &&
                   (previous["stages"][stage] == "done" || previous["stages"][stage] == "skipped");
      return finished;
    }

    /// The summary's entries that say what ran, before any stage.
    nlohmann::json summary_of_the_start(const CommandLine &line, const CaseParameters &parameters,
                                        const Launch &launch)
    {
      nlohmann::json summary;
      summary["case"] = case_name(line);
      summary["case_directory"] = fs::absolute(line.case_directory).string();
      summary["mode"] = base::to_string(mode_names, line.mode);
      summary["preset"] = line.preset.empty() ? nlohmann::json() : nlohmann::json(line.preset);
      summary["overrides"] = line.overrides;
      summary["threads"] = omp_get_max_threads();
      summary["processes"] = launch.processes;
      summary["started_utc"] = utc_now();
      summary["version"] = {{"project", DRUM_PROJECT_VERSION}, {"revision", DRUM_GIT_REVISION}};
      for (const auto &[library, version] : continuum::library_versions())
        summary["version"][library] = version;
      summary["parameters"] = parameters.to_json();
      return summary;
    }

    /// A folder of LAMMPS/LIGGGHTS dumps in --from becomes a run folder of
    /// this project (<output>/imported_dem), which every later stage reads
    /// as --from; then the DEM run behind --from goes into "dem_run".
    void take_the_dem_run_from(CommandLine &line, const CaseParameters &parameters,
                               const Launch &launch, RunContext &run)
    {
      if (line.from_directory.empty())
        return;
      if (!fs::exists(fs::path(line.from_directory) / "summary.json") &&
          !lammps_dump_files(line.from_directory, parameters.lammps_dump.file_pattern).empty())
        {
          if (launch.processes > 1)
            throw base::InputError("--from " + line.from_directory +
                                   ": LAMMPS/LIGGGHTS dumps are imported by one process; import "
                                   "them with --mode fit first, then give its imported_dem/");
          const fs::path imported = run.output / "imported_dem";
          run.begin_writing();
          run.summary["imported_dem"] =
              import_lammps_dumps(parameters.lammps_dump, run.summary["parameters"],
                                  line.from_directory, imported, parameters.observables,
                                  base::ProgressReporter::style_for_stderr(line.quiet));
          line.from_directory = imported.string();
        }
      nlohmann::json dem = dem_drum_of(dem_run_of(line, run.summary));
      if (!dem.is_null())
        {
          dem["directory"] = fs::absolute(line.from_directory).string();
          run.summary["dem_run"] = dem;
        }
    }

    int run_stages(const CommandLine &command_line, const CaseParameters &parameters,
                   std::ostream &err)
    {
      CommandLine line = command_line; // --from may become the imported dumps' folder
      const auto started = std::chrono::steady_clock::now();
      // Under mpirun every process runs the stages; only the first writes.
      const Launch launch = launch_by_mpirun();
      if (launch.processes > 1 && line.mode != Mode::continuum)
        throw base::InputError(
            "run_case under mpirun (" + std::to_string(launch.processes) +
            " processes) runs --mode continuum only: the DEM and the coarse-graining run in one "
            "process, with --threads for their OpenMP threads");
      const bool writes = launch.rank == 0;
      const fs::path output = output_directory_of(line, parameters);
      refuse_output_in_place_of_from(line, output);
      if (line.resume && writes && finished_run_in(output, line.mode))
        {
          err << "run_case: the run in " << output.string()
              << " is finished; --resume leaves it as it is\n";
          return success;
        }
      if (line.resume && !fs::exists(output / "checkpoint.h5"))
        throw base::InputError("--resume: no checkpoint in " + (output / "checkpoint.h5").string() +
                               ", nothing to resume");
      if (!line.from_directory.empty() && !fs::is_directory(line.from_directory))
        throw base::InputError("--from " + line.from_directory + ": no such folder");
      if (writes)
        refuse_occupied_output(line, output);
      const std::vector<std::string> stages = stages_of(line.mode);
      const bool runs_dem = std::find(stages.begin(), stages.end(), "dem") != stages.end();
      nlohmann::json summary;
      // What identifies this run's checkpoint, and the defaults at which a
      // parameter that an older checkpoint lacks is accepted.
      RunContext run{line,
                     parameters,
                     output,
                     summary,
                     err,
                     writes,
                     false,
                     checkpoint_parameters(parameters),
                     checkpoint_parameters(CaseParameters()),
                     {},
                     {}};
      // A checkpoint that cannot be resumed is refused before anything is written.
      if (line.resume && runs_dem)
        dem::check_checkpoint(output / "checkpoint.h5", run.fingerprint, run.default_fingerprint);
      if (line.threads)
        omp_set_num_threads(*line.threads);

      // A refused set-up leaves no trace: the folder it created goes again
      // if nothing was written into it.
      struct RemoveIfLeftEmpty
      {
        fs::path folder;
        bool created;
        ~RemoveIfLeftEmpty()
        {
          std::error_code ignored;
          if (created && fs::is_empty(folder, ignored))
            fs::remove(folder, ignored);
        }
      } remove_if_left_empty{output, writes && !fs::exists(output)};
      prepare_output_directory(output, writes);

      // Once the set-up is accepted (for the DEM, once its sample is built
      // and its checkpoint read): the earlier run's files go (--overwrite),
      // then this run's parameters.prm comes first.
      bool writing = false;
      run.begin_writing = [&] {
        if (writing || !writes)
          return;
        writing = true;
        if (line.overwrite)
          remove_previous_run(output);
        base::write_text_file_atomically(output / "parameters.prm",
                                         [&](std::ostream &out) { parameters.print_prm(out); });
      };
      run.write_summary = [&] {
        summary["wall_seconds"] =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
        if (writes)
          base::write_text_file_atomically(
              output / "summary.json", [&](std::ostream &out) { out << summary.dump(2) << '\n'; });
      };

      summary = summary_of_the_start(line, parameters, launch);
      take_the_dem_run_from(line, parameters, launch, run);
      for (const auto &stage : stages)
        {
          if (stage != "dem")
            run.begin_writing();
          // The stages done so far, on disk before the next begins: they stay
          // usable (--from) if it is cut off.
          if (summary.contains("stages"))
            run.write_summary();
          run.last_stage = stage == stages.back();
          const StageOutcome outcome = run_stage(stage, run);
          summary["stages"][stage] = outcome.status;
          if (!outcome.note.empty() && !line.quiet)
            err << "run_case: " << outcome.note << '\n';
          if (outcome.stop)
            {
              run.write_summary();
              if (!outcome.message.empty())
                err << "run_case: " << outcome.message << '\n';
              return *outcome.stop;
            }
        }

      run.write_summary();
      if (!line.quiet && writes)
        err << "run_case: wrote " << (output / "parameters.prm").string() << " and "
            << (output / "summary.json").string() << '\n';
      return success;
    }
  } // namespace

  int run_case(const std::vector<std::string> &arguments, std::ostream &out, std::ostream &err)
  {
    try
      {
        const CommandLine line = parse_command_line(arguments);
        if (line.help)
          {
            out << usage();
            return success;
          }
        CaseParameters parameters;
        if (line.print_parameters)
          {
            parameters.print_markdown(out);
            return success;
          }
        load_case(line, parameters);
        if (line.validate_only)
          {
            if (line.mode == Mode::full || line.mode == Mode::dem)
              check_dem_set_up(parameters);
            out << "# Case " << case_name(line) << ": parameters as resolved"
                << (line.preset.empty() ? "" : " with preset " + line.preset) << " and "
                << line.overrides.size() << " override(s)\n";
            parameters.print_prm(out);
            err << "run_case: case " << line.case_directory << " is valid\n";
            return success;
          }
        return run_stages(line, parameters, err);
      }
    catch (const base::InputError &error)
      {
        err << "run_case: error: " << error.what() << '\n';
        return bad_input;
      }
    catch (const std::exception &error)
      {
        // Not the input's fault (a file system or library failure): say so.
        err << "run_case: failed: " << error.what() << '\n';
        return failure;
      }
  }
} // namespace coupling
