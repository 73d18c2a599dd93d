#pragma once

#include <coupling/coarse_graining_stage.h>
#include <coupling/continuum_stage.h>
#include <coupling/lammps_dump.h>

#include <dem/parameters.h>

#include <deal.II/base/parameter_handler.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace coupling
{
  /// Where and how often a run writes its results.
  struct OutputParameters
  {
    static constexpr base::Range interval_range{0, 1e6, true};
    static constexpr base::Range checkpoint_interval_range{0, 1e9};
    static constexpr base::Range snapshots_per_rotation_range{1, 1000};
    static constexpr base::Range displacement_lag_range{0, 1, true};
    static constexpr base::Range displacement_lags_range{0, 100};

    std::string directory;            ///< empty: output/<case folder name> in the working directory
    double interval = 0.01;           ///< simulated time between outputs [s]
    double checkpoint_interval = 900; ///< wall time between checkpoints [s]; 0: every output
    std::int64_t snapshots_per_rotation = 1; ///< particle snapshots for the coarse-graining
    double displacement_lag = 0.02;          ///< [rotations] between lagged snapshots
    std::int64_t displacement_lags = 3;      ///< lagged snapshots after each snapshot

    void validate() const;
  };

  /// Every parameter of a case, bound to one deal.II ParameterHandler.
  ///
  /// Each component owns a plain struct (dem::SampleParameters, ...); this
  /// class declares each member once, with its unit and its allowed range,
  /// and the handler writes parsed values straight into the structs. Files
  /// are read in order (the case, then a preset, then `--set` overrides), a
  /// later value replacing an earlier one; validate() then checks what the
  /// patterns cannot (open bounds, relations between parameters).
  class CaseParameters
  {
  public:
    CaseParameters();

    CaseParameters(const CaseParameters &) = delete;
    CaseParameters &operator=(const CaseParameters &) = delete;

    dem::SampleParameters sample;
    dem::DrumParameters drum;
    dem::SimulationParameters simulation;
    OutputParameters output;
    dem::ObservableParameters observables;
    CoarseGrainingParameters coarse_graining;
    ContinuumParameters continuum;
    LammpsDumpParameters lammps_dump;

    /// Reads a parameter file and returns the number of its "set" lines.
    /// Throws base::InputError naming the file, the line and the parameter
    /// for an unknown name, a malformed line, a value outside its range or
    /// a parameter set twice (naming both lines).
    std::size_t parse_file(const std::filesystem::path &file);

    /// Applies one override "Section/Subsection/Name=value".
    void parse_override(const std::string &assignment);

    void validate() const;

    /// Every parameter as now resolved, in a form parse_file() reads back.
    void print_prm(std::ostream &out) const;

    /// {"Section": {"Name": value, ...}, ...} with numbers as numbers.
    nlohmann::json to_json() const;

    /// One Markdown table per section: name, default, unit, range, meaning.
    void print_markdown(std::ostream &out) const;

  private:
    enum class Kind
    {
      real,
      integer,
      boolean,
      text
    };

    struct Entry
    {
      std::vector<std::string> section;
      std::string name;
      std::string description;
      std::string unit;
      std::string allowed;
      std::string default_value;
      Kind kind;
    };

    void declare_parameters();
    /// Each section's parameters, in the order of the file.
    void declare_sample();
    void declare_drum();
    void declare_dem();
    void declare_output();
    void declare_observables();
    void declare_coarse_graining();
    void declare_continuum();
    void declare_lammps_dump();
    void enter(const std::string &section);
    void leave();

    void add(const std::string &name, double &value, const std::string &unit,
             const base::Range &range, const std::string &description);
    void add(const std::string &name, std::int64_t &value, const base::Range &range,
             const std::string &description);
    void add(const std::string &name, bool &value, const std::string &description);
    void add(const std::string &name, std::string &value, const std::string &description);
    void add(const std::string &name, std::vector<double> &values, const std::string &unit,
             const std::string &description);
    template <typename Enum, std::size_t n>
    void add(const std::string &name, Enum &value, const base::EnumNames<Enum, n> &names,
             const std::string &description);

    void declare(const std::string &name, const std::string &default_value,
                 const dealii::Patterns::PatternBase &pattern, Entry entry,
                 const std::function<void(const std::string &)> &action);

    /// Runs parse_input on @p input, turning deal.II's exceptions into base::InputError.
    void parse(std::istream &input, const std::string &source);

    std::string value(const Entry &entry) const;

    mutable dealii::ParameterHandler handler;
    std::vector<std::string> current_section;
    std::vector<Entry> entries;
  };
} // namespace coupling
