#include <coupling/dem_stage.h>

#include <dem/drum_run.h>

#include <omp.h>

namespace coupling
{
  nlohmann::json run_dem_stage(const CaseParameters &parameters, const dem::DrumRunControl &control)
  {
    const dem::DrumRunResult run =
        dem::run_drum(parameters.sample, parameters.drum, parameters.simulation,
                      parameters.output.interval, control);
    const double dt = parameters.simulation.time_step;

    nlohmann::json stability;
    for (const auto &limit : run.limits)
      stability[limit.name] = {{"limit_seconds", limit.value},
                               {"dt_fraction", dt / limit.value},
                               {"refuses", limit.refuses},
                               {"applies", limit.applies},
                               {"what", limit.description}};

    nlohmann::json dem;
    dem["particles"] = run.n_particles;
    dem["size_classes"] = {{"diameter_m", run.classes.diameter},
                           {"number_fraction", run.classes.number_fraction},
                           {"count", run.classes.count}};
    nlohmann::json sample = nlohmann::json::array();
    for (const auto &row : run.sample)
      sample.push_back({{"diameter_m", row.diameter},
                        {"count", row.count},
                        {"number_fraction", row.number_fraction},
                        {"number_fraction_eq4", row.number_fraction_eq4},
                        {"cumulative_volume_fraction", row.cumulative_volume_fraction},
                        {"cumulative_volume_fraction_eq4", row.cumulative_volume_fraction_eq4}});
    dem["sample_distribution"] = sample;
    // The seed gives d_c only as this range, for N_p = 50,000 at 20 % filling
    // and alpha from 2 to 5, and no length: the drum used is set by the
    // filling (docs/parameters.md), reported beside it.
    dem["drum"] = {{"seed_diameter_range_m", {1480e-6, 1800e-6}},
                   {"diameter_m", run.geometry.diameter},
                   {"length_m", run.geometry.length},
                   {"angular_velocity_rad_per_s", run.geometry.angular_velocity},
                   {"period_s", run.geometry.period}};
    dem["time_step_s"] = dt;
    dem["stability"] = stability;
    dem["warnings"] = run.warnings;
    dem["settling"] = {
        {"settled", run.settled}, {"time_s", run.settling_time}, {"steps", run.settling_steps}};
    dem["steps"] = run.settling_steps + run.rotation_steps;
    dem["rotations"] = run.rotations_done;
    dem["threads"] = omp_get_max_threads();
    dem["wall_seconds"] = run.wall_seconds;
    dem["particle_steps_per_second"] = run.particle_steps_per_second;
    dem["neighbor_list_builds"] = run.neighbor_rebuilds;
    dem["neighbor_pairs"] = run.tracked_pairs;
    dem["lost_particles"] = run.lost_particles;
    dem["largest_overlap_over_d_min"] = run.largest_overlap_share;
    dem["energy_J"] = {{"translational", run.final_energy.translational},
                       {"rotational", run.final_energy.rotational},
                       {"normal_spring", run.final_energy.normal_spring},
                       {"tangential_spring", run.final_energy.tangential_spring}};
    const auto &contacts = run.final_contacts;
    const std::size_t n_contacts = contacts.n_particle_contacts + contacts.n_wall_contacts;
    dem["contacts"] = {
        {"particle", contacts.n_particle_contacts},
        {"wall", contacts.n_wall_contacts},
        {"sliding_share", n_contacts ? double(contacts.n_sliding) / n_contacts : 0.0},
        {"coordination_number",
         run.n_particles ? 2.0 * contacts.n_particle_contacts / run.n_particles : 0.0}};
    dem["resumed"] = run.resumed;
    if (!run.blow_up.empty())
      dem["blow_up"] = run.blow_up;
    if (run.stopped_at_wall_time)
      dem["stopped_at_wall_time"] = true;
    return dem;
  }
} // namespace coupling
