#include <coupling/fit_stage.h>

#include <coupling/bed_mesh.h>
#include <coupling/coarse_graining_io.h>
#include <coupling/continuum_stage.h>
#include <coupling/diffusion_fit.h>
#include <coupling/kinematic_fit.h>

#include <base/atomic_file.h>
#include <base/hdf5_file.h>
#include <base/input_error.h>

#include <algorithm>
#include <chrono>
#include <iomanip>

namespace coupling
{
  namespace fs = std::filesystem;

  namespace
  {
    /// The snapshots of @p folder (snapshots/rotation_*.h5) by their N_r.
    std::vector<std::pair<double, fs::path>> snapshot_files(const fs::path &folder)
    {
      std::vector<std::pair<double, fs::path>> found;
      if (fs::is_directory(folder))
        for (const auto &entry : fs::directory_iterator(folder))
          if (entry.path().extension() == ".h5" &&
              entry.path().filename().string().rfind("rotation_", 0) == 0)
            found.emplace_back(
                base::Hdf5Reader(entry.path()).read_attribute<double>("/", "rotations"),
                entry.path());
      std::sort(found.begin(), found.end());
      return found;
    }

    /// snapshots/lagged/NAME_lag_1.h5, NAME_lag_2.h5, ... of NAME.h5, as
    /// many as there are in a row.
    std::vector<fs::path> lagged_snapshots_of(const fs::path &snapshot)
    {
      std::vector<fs::path> lagged;
      for (int j = 1;; ++j)
        {
          const fs::path file = snapshot.parent_path() / "lagged" /
                                (snapshot.stem().string() + "_lag_" + std::to_string(j) + ".h5");
          if (!fs::exists(file))
            return lagged;
          lagged.push_back(file);
        }
    }

    /// Each of the coarse-grained snapshots @p fields (the averaging
    /// window's) that has lagged snapshots, with their particles: as many
    /// lags as the first such record has.
    std::vector<DisplacementRecord>
    displacement_records(const FitInputs &inputs, const std::vector<CoarseGrainedFields> &fields,
                         const std::vector<double> &field_rotations)
    {
      std::vector<DisplacementRecord> records;
      const auto snapshots = snapshot_files(inputs.dem_directory / "snapshots");
      const int n_classes = static_cast<int>(inputs.diameters.size());
      for (std::size_t f = 0; f < fields.size(); ++f)
        for (const auto &[rotations, base] : snapshots)
          {
            if (std::abs(rotations - field_rotations[f]) > 1e-9)
              continue;
            std::vector<fs::path> later = lagged_snapshots_of(base);
            if (later.empty() || (!records.empty() && later.size() < records.front().lags.size()))
              break;
            if (!records.empty())
              later.resize(records.front().lags.size());
            const ParticleSnapshot first = read_particle_snapshot(base, inputs.density, n_classes);
            DisplacementRecord record{fields[f], first.position, first.size_class, {}, {}};
            for (const fs::path &path : later)
              {
                ParticleSnapshot next = read_particle_snapshot(path, inputs.density, n_classes);
                if (next.position.size() != first.position.size())
                  throw base::InputError(
                      path.string() + " holds " + std::to_string(next.position.size()) +
                      " particles, its snapshot " + std::to_string(first.position.size()));
                record.lags.push_back(next.time - first.time);
                record.later.push_back(std::move(next.position));
              }
            records.push_back(std::move(record));
            break;
          }
      return records;
    }

    /// The kinematic fit of A, or why there is none.
    nlohmann::json diffusion_fit_of(const FitInputs &inputs, const CoarseGrainedFields &average,
                                    const std::vector<CoarseGrainedFields> &snapshots,
                                    const std::vector<double> &rotations,
                                    const std::array<double, 2> &e, const FlowingLayerMask &mask,
                                    const fs::path &output)
    {
      fs::remove(output / "fit" / "displacements.csv"); // an earlier run's
      const auto records = displacement_records(inputs, snapshots, rotations);
      if (records.empty())
        return {{"diffusion_coefficient", nullptr},
                {"diffusion_note",
                 "no coarse-grained snapshot has lagged snapshots (snapshots/lagged/: "
                 "Output/Displacement lags = 0, or a run made before them): the continuum "
                 "takes Continuum/Diffusion coefficient"}};
      DiffusionFit fit;
      try
        {
          fit = fit_diffusion_coefficient(records, average, inputs.diameters, e, mask);
        }
      catch (const std::runtime_error &error)
        {
          return {{"diffusion_coefficient", nullptr},
                  {"diffusion_note", std::string("the fit of A failed: ") + error.what() +
                                         "; the continuum takes Continuum/Diffusion coefficient"}};
        }
      base::write_text_file_atomically(
          output / "fit" / "displacements.csv", [&](std::ostream &out) {
            out << "bin,mixing_term_m2_per_s,particles,lag_s,variance_m2,diffusion_m2_per_s\n"
                << std::setprecision(10);
            for (std::size_t b = 0; b < fit.bins.size(); ++b)
              for (std::size_t j = 0; j < fit.lags.size(); ++j)
                out << b << ',' << fit.bins[b].mixing_term << ',' << fit.bins[b].particles << ','
                    << fit.lags[j] << ',' << fit.bins[b].variance[j] << ',' << fit.bins[b].diffusion
                    << '\n';
          });
      return {{"diffusion_coefficient", fit.coefficient.slope},
              {"diffusion_coefficient_interval", {fit.coefficient.low, fit.coefficient.high}},
              {"diffusion_displacements", fit.coefficient.points},
              {"diffusion_records", records.size()},
              {"diffusion_record_coefficients", fit.coefficient.replicas},
              {"diffusion_lags_s", fit.lags},
              {"diffusion_variance_growth_exponent", fit.growth_exponent},
              {"diffusion_note",
               fit.growth_exponent > 1.3
                   ? "the displacements' variance grows faster than linearly over the lags "
                     "(exponent above 1.3): the spreading is not yet diffusive there, and A is "
                     "the rate over these lags rather than a diffusion coefficient"
                   : "the displacements' variance grows about linearly over the lags"}};
    }

    /// The per-class closure's profile, beside the polydisperse closure's
    /// S ln(d_k / d_first); with the per-class closure, its S becomes the
    /// fit's S (the polydisperse one is kept as segregation_length_polydisperse_m).
    nlohmann::json class_profile_of(const FitInputs &inputs, const CoarseGrainedFields &average,
                                    const std::vector<CoarseGrainedFields> &snapshots,
                                    const std::array<double, 2> &e, const FlowingLayerMask &mask,
                                    double diffusion_coefficient, const SlopeFit &polydisperse)
    {
      const ProfileFit profile =
          fit_class_profile(average, snapshots, inputs.diameters, e, diffusion_coefficient, mask);
      nlohmann::json lengths = nlohmann::json::array(), intervals = nlohmann::json::array(),
                     logarithmic = nlohmann::json::array();
      for (std::size_t k = 0; k < inputs.diameters.size(); ++k)
        {
          lengths.push_back(profile.lengths[k].slope);
          intervals.push_back({profile.lengths[k].low, profile.lengths[k].high});
          logarithmic.push_back(polydisperse.slope *
                                std::log(inputs.diameters[k] / inputs.diameters.front()));
        }
      nlohmann::json result = {{"class_segregation_lengths_m", lengths},
                               {"class_segregation_length_intervals_m", intervals},
                               {"polydisperse_class_segregation_lengths_m", logarithmic}};
      if (inputs.closure == continuum::SegregationClosure::per_class)
        {
          const double d_min = *std::min_element(inputs.diameters.begin(), inputs.diameters.end());
          const SlopeFit &s = profile.segregation_length;
          result.update({{"segregation_length_polydisperse_m", polydisperse.slope},
                         {"segregation_length_m", s.slope},
                         {"segregation_length_interval_m", {s.low, s.high}},
                         {"segregation_coefficient", s.slope / d_min},
                         {"segregation_coefficient_interval", {s.low / d_min, s.high / d_min}},
                         {"snapshot_slopes_m", s.replicas}});
        }
      return result;
    }
  } // namespace

  nlohmann::json run_fit_stage(const FitInputs &inputs, const fs::path &output)
  {
    const auto started = std::chrono::steady_clock::now();
    if (inputs.cross_section.empty() || !fs::exists(inputs.cross_section))
      throw base::InputError("the fit needs the coarse-grained cross-section "
                             "(fields/cross_section.h5): run the coarse-graining first");
    const CoarseGrainedFields average = read_coarse_grained_fields(inputs.cross_section, "average");
    // The averaging window's snapshots only: before it the bed is at rest or
    // the flow still setting in, which the averaged point estimate leaves out too.
    std::vector<double> all_rotations, rotations;
    std::vector<CoarseGrainedFields> snapshots;
    {
      std::vector<CoarseGrainedFields> all =
          read_snapshot_fields(inputs.cross_section, &all_rotations);
      const double window_start = base::Hdf5Reader(inputs.cross_section)
                                      .read_attribute<double>("/", "average_from_rotations");
      for (std::size_t f = 0; f < all.size(); ++f)
        if (all_rotations[f] >= window_start - 1e-9)
          {
            snapshots.push_back(std::move(all[f]));
            rotations.push_back(all_rotations[f]);
          }
    }
    const BedRegion bed = find_bed_region(average, inputs.drum_radius);
    const std::array<double, 2> e{{bed.normal[0], bed.normal[1]}};

    const FlowingLayerMask mask;
    fs::create_directories(output / "fit");
    // A first: the fit of S takes its diffusive velocity out (ModelDiffusion);
    // A's fit pools the variance within each class, so it does not need S.
    const nlohmann::json diffusion =
        diffusion_fit_of(inputs, average, snapshots, rotations, e, mask, output);
    const nlohmann::json &fitted_a = diffusion["diffusion_coefficient"];
    const bool kinematic_a = fitted_a.is_number() && fitted_a.get<double>() > 0;
    const double a = kinematic_a ? fitted_a.get<double>() : inputs.case_diffusion_coefficient;
    const SlopeFit fit =
        fit_segregation_length(average, snapshots, inputs.diameters, inputs.closure, e, a, mask);
    const SlopeFit without_diffusion =
        fit_segregation_length(average, {}, inputs.diameters, inputs.closure, e, 0, mask);
    const auto samples =
        segregation_samples(average, mask.nodes(average), inputs.diameters, inputs.closure, e, a);
    base::write_text_file_atomically(
        output / "fit" / "segregation_velocity.csv", [&](std::ostream &out) {
          out << "size_class,shear_term_per_s,segregation_velocity_m_per_s,weight,"
                 "diffusive_velocity_m_per_s\n"
              << std::setprecision(10);
          for (const SegregationSample &s : samples)
            out << s.size_class << ',' << s.shear_term << ',' << s.segregation_velocity << ','
                << s.weight << ',' << s.diffusive_velocity << '\n';
        });

    const double d_min = *std::min_element(inputs.diameters.begin(), inputs.diameters.end());
    nlohmann::json kinematic = {
        {"segregation_length_m", fit.slope},
        {"segregation_length_interval_m", {fit.low, fit.high}},
        {"segregation_coefficient", fit.slope / d_min},
        {"segregation_coefficient_interval", {fit.low / d_min, fit.high / d_min}},
        {"points", fit.points},
        {"snapshots", fit.replicas.size()},
        {"snapshot_slopes_m", fit.replicas},
        {"closure", base::to_string(continuum::closure_names, inputs.closure)},
        {"segregation_length_without_diffusion_m", without_diffusion.slope},
        {"diffusive_velocity_coefficient", a},
        {"diffusive_velocity_coefficient_source",
         kinematic_a ? "kinematic fit" : "Continuum/Diffusion coefficient"},
        {"direction", "surface normal"},
        {"surface_normal_xz", {e[0], e[1]}},
        {"flowing_layer",
         {{"shear_fraction_of_p99", mask.shear_fraction},
          {"volume_fraction_fraction_of_p95", mask.volume_fraction_fraction}}}};
    if (inputs.closure != continuum::SegregationClosure::bidisperse)
      try
        {
          kinematic.update(class_profile_of(inputs, average, snapshots, e, mask, a, fit));
        }
      catch (const std::exception &error)
        {
          // Only the per-class closure needs it: the polydisperse goes on without.
          if (inputs.closure == continuum::SegregationClosure::per_class)
            throw;
          kinematic["class_profile_note"] = error.what();
        }
    kinematic.update(diffusion);
    // The plot reads it before summary.json is written.
    base::write_text_file_atomically(output / "fit" / "kinematic_fit.json",
                                     [&](std::ostream &out) { out << kinematic.dump(2) << '\n'; });
    return {{"kinematic", kinematic},
            {"files",
             {{"segregation_velocity", "fit/segregation_velocity.csv"},
              {"displacements", kinematic.contains("diffusion_records")
                                    ? nlohmann::json("fit/displacements.csv")
                                    : nlohmann::json()},
              {"kinematic_fit", "fit/kinematic_fit.json"}}},
            {"wall_seconds",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count()}};
  }
} // namespace coupling
