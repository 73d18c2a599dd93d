#include <coupling/fit_stage.h>

#include <coupling/bed_mesh.h>
#include <coupling/coarse_graining_io.h>
#include <coupling/continuum_stage.h>
#include <coupling/kinematic_fit.h>

#include <dem/atomic_file.h>
#include <dem/hdf5_file.h>
#include <dem/input_error.h>

#include <algorithm>
#include <chrono>
#include <iomanip>

namespace coupling
{
  namespace fs = std::filesystem;

  nlohmann::json run_fit_stage(const FitInputs &inputs, const fs::path &output)
  {
    const auto started = std::chrono::steady_clock::now();
    if (inputs.cross_section.empty() || !fs::exists(inputs.cross_section))
      throw dem::InputError("the fit needs the coarse-grained cross-section "
                            "(fields/cross_section.h5): run the coarse-graining first");
    const CoarseGrainedFields average = read_coarse_grained_fields(inputs.cross_section, "average");
    const std::vector<CoarseGrainedFields> snapshots = read_snapshot_fields(inputs.cross_section);
    const BedRegion bed = find_bed_region(average, inputs.drum_radius);
    const std::array<double, 2> e{{bed.normal[0], bed.normal[1]}};

    const FlowingLayerMask mask;
    const SlopeFit fit =
        fit_segregation_length(average, snapshots, inputs.diameters, inputs.closure, e, mask);
    const auto samples =
        segregation_samples(average, mask.nodes(average), inputs.diameters, inputs.closure, e);
    fs::create_directories(output / "fit");
    dem::write_text_file_atomically(output / "fit" / "segregation_velocity.csv",
                                    [&](std::ostream &out) {
                                      out << "size_class,shear_term_per_s,"
                                             "segregation_velocity_m_per_s,weight\n"
                                          << std::setprecision(10);
                                      for (const SegregationSample &s : samples)
                                        out << s.size_class << ',' << s.shear_term << ','
                                            << s.segregation_velocity << ',' << s.weight << '\n';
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
        {"closure", dem::to_string(closure_names, inputs.closure)},
        {"direction", "surface normal"},
        {"surface_normal_xz", {e[0], e[1]}},
        {"flowing_layer",
         {{"shear_fraction_of_p99", mask.shear_fraction},
          {"volume_fraction_fraction_of_p95", mask.volume_fraction_fraction}}},
        {"diffusion_coefficient", nullptr},
        {"diffusion_note", "the kinematic fit of A (mean-square displacement normal to the flow) "
                           "is not implemented yet: the continuum takes Continuum/Diffusion "
                           "coefficient"}};
    // The plot reads it before summary.json is written.
    dem::write_text_file_atomically(output / "fit" / "kinematic_fit.json",
                                    [&](std::ostream &out) { out << kinematic.dump(2) << '\n'; });
    return {{"kinematic", kinematic},
            {"files",
             {{"segregation_velocity", "fit/segregation_velocity.csv"},
              {"kinematic_fit", "fit/kinematic_fit.json"}}},
            {"wall_seconds",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count()}};
  }
} // namespace coupling
