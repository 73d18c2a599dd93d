#include <coupling/dem_stage.h>

#include <dem/drum_run.h>

#include <omp.h>

#include <cmath>
#include <csignal>

namespace coupling
{
  namespace
  {
    /// NaN (an undefined observable) as null, which JSON can hold.
    nlohmann::json number(double value)
    {
      return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
    }

    nlohmann::json row_summary(const dem::ObservableRow &row)
    {
      nlohmann::json summary;
      for (const dem::ObservableColumn &column : dem::observable_columns())
        if (column.json_key)
          summary[column.json_key] = number(column.get(row));
      return summary;
    }
  } // namespace

  /// The last sample, the averages over the window, and the flow regime:
  /// rolling (a steady surface) unless beta or the active share swing as a
  /// slumping bed's avalanches make them (beta by more than 3 degrees rms,
  /// or the active share below half its mean at some sample).
  nlohmann::json observables_summary(const dem::DrumObservables &observables)
  {
    const auto spread = observables.window_spread();
    const dem::ObservableRow mean = observables.window_average();
    const bool rolling = spread.samples > 0 && spread.beta_deviation < 3 &&
                         spread.active_min > 0.5 * mean.active_share;
    nlohmann::json forces = nlohmann::json::array();
    for (const auto &f : observables.class_forces())
      forces.push_back({{"diameter_m", f.diameter},
                        {"samples", f.samples},
                        {"f_x_N", {number(f.mean[0]), number(f.deviation[0])}},
                        {"f_z_N", {number(f.mean[1]), number(f.deviation[1])}},
                        {"f_r_N", {number(f.mean[2]), number(f.deviation[2])}},
                        {"f_y_left_N", {number(f.mean[3]), number(f.deviation[3])}},
                        {"f_y_right_N", {number(f.mean[4]), number(f.deviation[4])}}});
    return {{"last", row_summary(observables.rows().back())},
            {"average", row_summary(mean)},
            {"averaging_from_rotations", observables.window_start()},
            {"samples_averaged", spread.samples},
            {"beta_from_vertical_spread_deg",
             {{"deviation", number(spread.beta_deviation)},
              {"min", number(spread.beta_min)},
              {"max", number(spread.beta_max)}}},
            {"active_share_spread",
             {{"deviation", number(spread.active_deviation)},
              {"min", number(spread.active_min)},
              {"max", number(spread.active_max)}}},
            {"regime", spread.samples == 0 ? "unknown"
                       : rolling           ? "rolling"
                                           : "slumping"},
            {"mixing_cell_size_m", observables.mixing_cell_size()},
            {"zone_D_radius_m", observables.zone_d_radius()},
            {"forces_by_diameter", forces},
            {"seed",
             {{"beta_from_vertical_deg", {40.75, 1.75}},
              {"active_share", 0.375},
              {"passive_share", 0.625},
              {"zone_D_share_start", 0.52}}}};
  }

  std::string signal_name(int signal)
  {
    switch (signal)
      {
      case SIGTERM:
        return "SIGTERM";
      case SIGINT:
        return "SIGINT";
      }
    return "signal " + std::to_string(signal);
  }

  nlohmann::json run_dem_stage(const CaseParameters &parameters, const dem::DrumRunControl &control)
  {
    const dem::DrumRunResult run =
        dem::run_drum(parameters.sample, parameters.drum, parameters.simulation,
                      parameters.observables, parameters.output.interval, control);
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
    dem["steps_per_smallest_contact"] = {{"pair", run.steps_per_smallest_contact.pair},
                                         {"wall", run.steps_per_smallest_contact.wall}};
    dem["warnings"] = run.warnings;
    // A start state skips the settling: its packing is turned at once.
    dem["start_state"] = parameters.sample.start_state.empty() ? "filled and settled"
                                                               : parameters.sample.start_state;
    dem["settling"] = {
        {"settled", run.settled}, {"time_s", run.settling_time}, {"steps", run.settling_steps}};
    dem["steps"] = run.settling_steps + run.rotation_steps;
    dem["rotations"] = run.rotations_done;
    dem["threads"] = omp_get_max_threads();
    dem["wall_seconds"] = run.wall_seconds;
    dem["estimated_turning_wall_seconds"] = number(run.estimated_turning_seconds);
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
    if (run.observables && !run.observables->rows().empty())
      dem["observables"] = observables_summary(*run.observables);
    dem["resumed"] = run.resumed;
    if (!run.blow_up.empty())
      dem["blow_up"] = run.blow_up;
    if (run.stopped_at_wall_time)
      dem["stopped_at_wall_time"] = true;
    if (run.stopped_by_signal != 0)
      dem["stopped_by_signal"] = signal_name(run.stopped_by_signal);
    return dem;
  }
} // namespace coupling
