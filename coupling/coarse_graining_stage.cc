#include <coupling/coarse_graining_stage.h>

#include <coupling/bed_mesh.h>
#include <coupling/coarse_graining_io.h>

#include <deal.II/base/data_out_base.h>

#include <base/atomic_file.h>
#include <base/hdf5_file.h>
#include <base/input_error.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

namespace coupling
{
  void CoarseGrainingParameters::validate() const
  {
    base::require_in_range("Coarse graining/Mesh refinements", mesh_refinements,
                           mesh_refinements_range);
    base::require_in_range("Coarse graining/Element degree", element_degree, element_degree_range);
    base::require_in_range("Coarse graining/Width", width, width_range);
    base::require_in_range("Coarse graining/Grid spacing", grid_spacing, grid_spacing_range);
    base::require_in_range("Coarse graining/Slab half length", slab_half_length,
                           slab_half_length_range);
    base::require_in_range("Coarse graining/Reference solid fraction", reference_solid_fraction,
                           reference_solid_fraction_range);
  }

  namespace
  {
    namespace fs = std::filesystem;
    using Clock = std::chrono::steady_clock;

    double seconds_since(Clock::time_point start)
    {
      return std::chrono::duration<double>(Clock::now() - start).count();
    }

    /// The DEM run's snapshots in the order of their rotations; the final
    /// particles.h5 joins them unless a snapshot holds the same state.
    std::vector<std::pair<double, fs::path>> list_snapshots(const fs::path &directory)
    {
      std::vector<std::pair<double, fs::path>> found;
      auto add = [&](const fs::path &file) {
        const double rotations = base::Hdf5Reader(file).read_attribute<double>("/", "rotations");
        for (const auto &[other, path] : found)
          if (std::abs(other - rotations) < 1e-9)
            return;
        found.emplace_back(rotations, file);
      };
      if (fs::is_directory(directory / "snapshots"))
        for (const auto &entry : fs::directory_iterator(directory / "snapshots"))
          if (entry.path().extension() == ".h5" &&
              entry.path().filename().string().rfind("rotation_", 0) == 0)
            add(entry.path());
      if (fs::is_regular_file(directory / "particles.h5"))
        add(directory / "particles.h5");
      std::sort(found.begin(), found.end());
      if (found.empty())
        throw base::InputError("no DEM snapshots in " + directory.string() +
                               " (snapshots/rotation_N.h5 or particles.h5): run the DEM stage "
                               "first, or give --from the folder of a run");
      return found;
    }

    Grid regular_grid(Coordinates coordinates, std::vector<std::pair<double, double>> ranges,
                      double spacing)
    {
      Grid grid;
      grid.coordinates = coordinates;
      grid.spacing = spacing;
      for (const auto &[low, high] : ranges)
        {
          grid.origin.push_back(low);
          grid.n.push_back(static_cast<std::size_t>(std::ceil((high - low) / spacing)) + 1);
        }
      return grid;
    }

    /// A 1-D profile as CSV: the coordinate, the weight, the concentrations,
    /// the velocity, the stress tensor, p, the shear rate and T.
    void write_profile_csv(const fs::path &path, const CoarseGrainedFields &fields,
                           const std::string &coordinate)
    {
      base::write_text_file_atomically(path, [&](std::ostream &out) {
        out << "# " << coordinate << " [m], solid volume per length [m^3/m]";
        for (int k = 0; k < fields.n_classes; ++k)
          out << ", c_" << k << " [1]";
        out << ", u_x, u_y, u_z [m/s]";
        for (const char *ab : {"xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"})
          out << ", sigma_" << ab;
        out << " [Pa], p [Pa], shear rate [1/s], T [m^2/s^2]\n" << std::setprecision(9);
        for (std::size_t node = 0; node < fields.grid.n_nodes(); ++node)
          {
            out << fields.grid.origin[0] + node * fields.grid.spacing << ','
                << fields.volume_fraction[node];
            for (int k = 0; k < fields.n_classes; ++k)
              out << ',' << fields.concentration(node, k);
            for (int a = 0; a < 3; ++a)
              out << ',' << fields.velocity[3 * node + a];
            for (int ab = 0; ab < 9; ++ab)
              out << ','
                  << fields.kinetic_stress[9 * node + ab] + fields.contact_stress[9 * node + ab];
            out << ',' << fields.pressure[node] << ',' << fields.shear_rate[node] << ','
                << fields.granular_temperature[node] << '\n';
          }
      });
    }

    /// A grid's coarse-graining: the fields of each snapshot go to the HDF5
    /// file as they come, the window's into the time average.
    struct GridRun
    {
      std::string name;
      Grid grid;
      CoarseGrainingSettings settings;
      std::unique_ptr<base::Hdf5Writer> file;
      TimeAverage average;
      /// Per rotation N: the snapshots with N < N_r <= N + 1 (the first, at
      /// N_r near 0, in rotation 0).
      std::map<std::int64_t, TimeAverage> per_rotation;
      std::vector<std::pair<std::string, double>> groups;
      std::vector<double> particle_seconds, contact_seconds;
    };

    /// The bed below the averaged cross-section's free surface, meshed, and
    /// the averaged fields projected onto it, written as a VTU file.
    nlohmann::json project_onto_bed(const CoarseGrainingParameters &parameters,
                                    const BedRegion &bed, const CoarseGrainedFields &mean,
                                    const fs::path &folder, const fs::path &snapshots_file,
                                    const std::vector<std::pair<std::string, double>> &groups)
    {
      const fs::path file = folder / "bed_average.vtu";
      dealii::Triangulation<2> mesh;
      make_bed_mesh(bed, static_cast<unsigned int>(parameters.mesh_refinements), mesh);
      const BedProjection<2> projection(mesh, static_cast<unsigned int>(parameters.element_degree));

      const std::size_t n = mean.grid.n_nodes();
      auto per_node = [&](auto &&value) {
        std::vector<double> values(n);
        for (std::size_t node = 0; node < n; ++node)
          values[node] = value(node);
        return values;
      };
      // nu, the concentrations, u and the volume flux of @p fields.
      auto project_basic_fields = [&](const CoarseGrainedFields &fields) {
        std::map<std::string, dealii::Vector<double>> result;
        auto project = [&](const std::string &name, std::vector<double> values) {
          result[name] = projection.project(GridFunction<2>(fields.grid, std::move(values)));
        };
        project("volume_fraction", fields.volume_fraction);
        for (int k = 0; k < fields.n_classes; ++k)
          project("concentration_class_" + std::to_string(k),
                  per_node([&](std::size_t node) { return fields.concentration(node, k); }));
        for (const auto &[a, axis] : {std::pair{0, "x"}, std::pair{2, "z"}})
          {
            project(std::string("velocity_") + axis, per_node([&, a = a](std::size_t node) {
                      return fields.velocity[3 * node + a];
                    }));
            project(std::string("volume_flux_") + axis, per_node([&, a = a](std::size_t node) {
                      return fields.volume_fraction[node] * fields.velocity[3 * node + a];
                    }));
          }
        return result;
      };

      // Each snapshot on the same mesh, as a time series for ParaView.
      std::vector<std::pair<double, std::string>> series;
      for (const auto &[group, rotations] : groups)
        {
          const std::string name = "bed_" + group + ".vtu";
          projection.write_vtu(folder / name, project_basic_fields(read_coarse_grained_fields(
                                                  snapshots_file, group)));
          series.emplace_back(rotations, name);
        }
      base::write_text_file_atomically(folder / "bed.pvd", [&](std::ostream &out) {
        dealii::DataOutBase::write_pvd_record(out, series);
      });

      std::map<std::string, dealii::Vector<double>> projected = project_basic_fields(mean);
      auto project = [&](const std::string &name, std::vector<double> values) {
        projected[name] = projection.project(GridFunction<2>(mean.grid, std::move(values)));
      };
      project("shear_rate", mean.shear_rate);
      project("pressure", mean.pressure);

      // The continuum needs a velocity that conserves mass on the mesh: the
      // volume flux nu u (the model with the DEM's dilatancy) and u itself
      // (nu taken constant, as the Lueptow group's model) projected onto
      // fields without divergence or flux through the boundary.
      const SolenoidalProjection stream(mesh, static_cast<unsigned int>(parameters.element_degree));
      auto component = [&](auto &&value) { return GridFunction<2>(mean.grid, per_node(value)); };
      const GridFunction<2> flux_x = component(
          [&](std::size_t node) { return mean.volume_fraction[node] * mean.velocity[3 * node]; });
      const GridFunction<2> flux_z = component([&](std::size_t node) {
        return mean.volume_fraction[node] * mean.velocity[3 * node + 2];
      });
      const GridFunction<2> velocity_x =
          component([&](std::size_t node) { return mean.velocity[3 * node]; });
      const GridFunction<2> velocity_z =
          component([&](std::size_t node) { return mean.velocity[3 * node + 2]; });
      const dealii::Vector<double> flux_stream = stream.project(flux_x, flux_z);
      const dealii::Vector<double> velocity_stream = stream.project(velocity_x, velocity_z);
      projected["solenoidal_volume_flux_x"] = projection.project_curl(stream, flux_stream, 0);
      projected["solenoidal_volume_flux_z"] = projection.project_curl(stream, flux_stream, 1);
      projected["solenoidal_velocity_x"] = projection.project_curl(stream, velocity_stream, 0);
      projected["solenoidal_velocity_z"] = projection.project_curl(stream, velocity_stream, 1);
      projection.write_vtu(file, projected);

      const double mean_solid_fraction =
          projection.integral(projected.at("volume_fraction")) / bed.area();
      const dealii::Functions::ZeroFunction<2> zero;
      auto report = [&](const dealii::Vector<double> &psi, const GridFunction<2> &x,
                        const GridFunction<2> &z, const std::string &x_name,
                        const std::string &z_name) {
        const FluxDefect before =
            flux_defect(projection, projected.at(x_name), projected.at(z_name));
        const FluxDefect after = stream.defect(psi);
        const dealii::Vector<double> none(psi.size());
        return nlohmann::json{
            {"before",
             {{"divergence", before.divergence}, {"boundary_flux", before.boundary_flux}}},
            {"after", {{"divergence", after.divergence}, {"boundary_flux", after.boundary_flux}}},
            {"relative_change", stream.l2_distance(psi, x, z) / stream.l2_distance(none, x, z)}};
      };
      // The two models' volume fluxes: curl psi_q against nu_mean curl psi_u.
      dealii::Vector<double> difference = flux_stream;
      difference.add(-mean_solid_fraction, velocity_stream);
      const nlohmann::json flux_projection = {
          {"method", "stream function psi = 0 on the boundary, u = curl psi (L2-closest)"},
          {"defect_units", "divergence: ||div q|| R / ||q||; boundary_flux: rms(q.n) / rms(|q|)"},
          {"volume_flux", report(flux_stream, flux_x, flux_z, "volume_flux_x", "volume_flux_z")},
          {"velocity_constant_nu",
           report(velocity_stream, velocity_x, velocity_z, "velocity_x", "velocity_z")},
          {"mean_solid_fraction", mean_solid_fraction},
          {"flux_difference_constant_nu", stream.l2_distance(difference, zero, zero) /
                                              stream.l2_distance(flux_stream, zero, zero)}};

      // The share of the (y-averaged) solid that lies inside the mesh: the
      // rest is the kernel's fringe above the surface and beyond the wall.
      double on_grid = 0;
      for (const double nu : mean.volume_fraction)
        on_grid += nu;
      on_grid *= mean.grid.spacing * mean.grid.spacing;
      return {
          {"file", (fs::path("fields") / file.filename()).string()},
          {"snapshots", "fields/bed.pvd"},
          {"slope_angle_from_horizontal_deg", bed.slope_angle()},
          {"surface_offset_m", bed.offset},
          {"area_m2", bed.area()},
          {"refinements", parameters.mesh_refinements},
          {"element_degree", parameters.element_degree},
          {"cells", mesh.n_active_cells()},
          {"dofs_per_field", projection.dofs().n_dofs()},
          {"solid_share_inside", projection.integral(projected.at("volume_fraction")) / on_grid},
          {"flux_projection", flux_projection}};
    }

    /// The averaged 3-D fields projected onto the 3-D bed: nu, the
    /// concentrations and u, written as a VTU file.
    nlohmann::json project_onto_bed(const CoarseGrainingParameters &parameters,
                                    const BedRegion &bed, double half_length,
                                    const CoarseGrainedFields &mean, const fs::path &file)
    {
      dealii::Triangulation<3> mesh;
      make_bed_mesh(bed, static_cast<unsigned int>(parameters.mesh_refinements), half_length, 0,
                    mesh);
      const BedProjection<3> projection(mesh, static_cast<unsigned int>(parameters.element_degree));
      const std::size_t n = mean.grid.n_nodes();
      std::map<std::string, dealii::Vector<double>> projected;
      auto project = [&](const std::string &name, auto &&value) {
        std::vector<double> values(n);
        for (std::size_t node = 0; node < n; ++node)
          values[node] = value(node);
        projected[name] = projection.project(GridFunction<3>(mean.grid, std::move(values)));
      };
      project("volume_fraction", [&](std::size_t node) { return mean.volume_fraction[node]; });
      for (int k = 0; k < mean.n_classes; ++k)
        project("concentration_class_" + std::to_string(k),
                [&](std::size_t node) { return mean.concentration(node, k); });
      for (int a = 0; a < 3; ++a)
        project(std::string("velocity_") + "xyz"[a],
                [&](std::size_t node) { return mean.velocity[3 * node + a]; });

      // The volume flux made divergence-free and tangential to the boundary
      // in the weak sense of the elements (the stream function is 2-D only).
      std::vector<GridFunction<3>> flux;
      for (int a = 0; a < 3; ++a)
        {
          std::vector<double> values(n);
          for (std::size_t node = 0; node < n; ++node)
            values[node] = mean.volume_fraction[node] * mean.velocity[3 * node + a];
          flux.emplace_back(mean.grid, std::move(values));
        }
      const std::vector<const dealii::Function<3> *> q{&flux[0], &flux[1], &flux[2]};
      const WeakLerayProjection<3> leray(mesh,
                                         static_cast<unsigned int>(parameters.element_degree));
      const dealii::Vector<double> phi = leray.potential(q);
      double change = 0, size = 0;
      for (unsigned int a = 0; a < 3; ++a)
        {
          const std::string axis(1, "xyz"[a]);
          projected["volume_flux_" + axis] = projection.project(flux[a]);
          projected["solenoidal_volume_flux_" + axis] =
              projection.project_corrected(flux[a], leray.dofs(), phi, a);
          dealii::Vector<double> difference = projected["solenoidal_volume_flux_" + axis];
          difference -= projected["volume_flux_" + axis];
          change += difference.norm_sqr();
          size += projected["volume_flux_" + axis].norm_sqr();
        }
      projection.write_vtu(file, projected);
      double on_grid = 0;
      for (const double nu : mean.volume_fraction)
        on_grid += nu;
      on_grid *= std::pow(mean.grid.spacing, 3);
      return {
          {"file", (fs::path("fields") / file.filename()).string()},
          {"cells", mesh.n_active_cells()},
          {"dofs_per_field", projection.dofs().n_dofs()},
          {"solid_share_inside", projection.integral(projected.at("volume_fraction")) / on_grid},
          {"flux_projection",
           {{"method", "weak Leray: u = q - grad phi, (grad phi, grad v) = (q, grad v)"},
            {"weak_divergence_after", leray.weak_divergence(q, phi)},
            {"relative_change_of_the_nodal_values", std::sqrt(change / size)}}}};
    }

    double median(std::vector<double> values)
    {
      if (values.empty())
        return 0;
      std::sort(values.begin(), values.end());
      return values[values.size() / 2];
    }

    /// The mass check of a cross-section: the grid integral of rho times
    /// the slab's length against the mass of the particles in the slab.
    double mass_relative_error(const CoarseGrainedFields &fields, const ParticleSnapshot &snapshot,
                               double spacing, double slab_half_length)
    {
      double integral = 0, mass = 0;
      for (const double rho : fields.density)
        integral += rho;
      integral *= spacing * spacing * 2 * slab_half_length;
      for (std::size_t i = 0; i < snapshot.position.size(); ++i)
        if (std::abs(snapshot.position[i].y()) < slab_half_length)
          mass += snapshot.mass[i];
      return integral / mass - 1;
    }

    /// One snapshot on every grid: its fields into each grid's file, the
    /// window's and the rotation's averages. Returns its entry of the
    /// summary's "snapshots".
    nlohmann::json coarse_grain_snapshot(const ParticleSnapshot &snapshot, double rotations,
                                         const std::string &file, const std::string &group,
                                         bool contact_stress, double spacing, double window_start,
                                         std::vector<GridRun> &runs)
    {
      nlohmann::json entry = {{"file", file},
                              {"group", group},
                              {"rotations", rotations},
                              {"particles", snapshot.position.size()},
                              {"contacts", snapshot.contacts.size()}};
      for (GridRun &run : runs)
        {
          const auto particle_start = Clock::now();
          CoarseGrainedFields fields = coarse_grain(snapshot, run.grid, run.settings, false);
          run.particle_seconds.push_back(seconds_since(particle_start));
          if (contact_stress)
            {
              const auto contact_start = Clock::now();
              add_contact_stress(snapshot, run.settings, fields);
              run.contact_seconds.push_back(seconds_since(contact_start));
            }
          if (run.name == "cross_section")
            entry["mass_relative_error"] =
                mass_relative_error(fields, snapshot, spacing, run.settings.slab_half_length);
          write_coarse_grained_fields(*run.file, group, fields, rotations, snapshot.time);
          run.groups.emplace_back(group, rotations);
          if (rotations >= window_start - 1e-9)
            run.average.add(fields);
          run.per_rotation[std::max<std::int64_t>(
                               0, static_cast<std::int64_t>(std::ceil(rotations - 1e-9)) - 1)]
              .add(fields);
        }
      return entry;
    }

    /// A grid's averages (the window's, each rotation's), its grid and what
    /// its file's attributes say of it; then the file is committed.
    /// Returns the groups of the rotations' averages.
    std::vector<std::pair<std::string, double>>
    write_averages(GridRun &run, const CoarseGrainedFields &mean, double window_start, double last)
    {
      auto &file = *run.file;
      write_coarse_grained_fields(file, "average", mean, last, 0);
      std::vector<std::pair<std::string, double>> rotation_groups;
      for (const auto &[rotation, average] : run.per_rotation)
        {
          const std::string group = "rotation_" + std::to_string(rotation);
          write_coarse_grained_fields(file, group, average.result(), rotation + 1.0, 0);
          file.write_attribute(group, "averaged_snapshots",
                               static_cast<std::int64_t>(average.size()));
          rotation_groups.emplace_back(group, rotation + 1.0);
        }
      write_grid(file, mean);
      file.write_attribute("/", "coordinates",
                           std::string(run.grid.dimension() == 3   ? "x y z"
                                       : run.grid.dimension() == 2 ? "x z (mean over y)"
                                       : run.name == "profile_y"   ? "y"
                                                                   : "r"));
      file.write_attribute("/", "kernel",
                           std::string(base::to_string(kernel_names, run.settings.kernel)));
      file.write_attribute("/", "width_m", run.settings.width);
      file.write_attribute("/", "slab_half_length_m", run.settings.slab_half_length);
      file.write_attribute("/", "average_from_rotations", window_start);
      file.write_attribute("/", "average_to_rotations", last);
      file.write_attribute("/", "averaged_snapshots",
                           static_cast<std::int64_t>(run.average.size()));
      file.write_attribute("/", "stress_sign", std::string("positive in compression"));
      file.write_attribute("/", "storage",
                           std::string("nodes as (z, y, x) with x fastest, then components; "
                                       "1-D profiles in their coordinate's order"));
      if (run.name == "profile_r")
        {
          file.write("grid/line_direction_xz", std::vector<double>{run.settings.line_direction[0],
                                                                   run.settings.line_direction[1]});
        }
      file.commit();
      return rotation_groups;
    }
  } // namespace

  nlohmann::json run_coarse_graining_stage(const CoarseGrainingParameters &parameters,
                                           double averaging_start,
                                           const nlohmann::json &dem_summary,
                                           const nlohmann::json &dem_parameters,
                                           const fs::path &dem_directory, const fs::path &output,
                                           base::ProgressReporter::Style progress)
  {
    const auto started = Clock::now();
    const auto snapshots = list_snapshots(dem_directory);
    const double density = dem_parameters.at("DEM").at("Density").get<double>();
    const int n_classes = dem_parameters.at("Sample").at("Number of size classes").get<int>();
    const double radius = 0.5 * dem_summary.at("drum").at("diameter_m").get<double>();
    const double half_length = 0.5 * dem_summary.at("drum").at("length_m").get<double>();
    // The r axis of the DEM's stress profile: through the drum's axis,
    // normal to the averaged free surface, into the bed.
    double beta = 0;
    if (dem_summary.contains("observables"))
      beta =
          dem_summary["observables"]["average"].value("beta_from_horizontal_deg", 0.0) * M_PI / 180;

    const ParticleSnapshot first =
        read_particle_snapshot(snapshots.front().second, density, n_classes);
    const double mean_diameter = first.mean_diameter();
    CoarseGrainingSettings settings;
    settings.kernel = parameters.kernel;
    settings.width = parameters.width_unit == WidthUnit::metre ? parameters.width
                                                               : parameters.width * mean_diameter;
    settings.slab_half_length =
        parameters.slab_half_length > 0 ? parameters.slab_half_length : half_length;
    settings.line_direction = {{-std::sin(beta), -std::cos(beta)}};
    settings.reference_solid_fraction = parameters.reference_solid_fraction;
    const double spacing = parameters.grid_spacing * settings.width;
    const double reach =
        parameters.kernel == KernelType::gaussian ? 3 * settings.width : 2 * settings.width;
    const double across = radius + reach, along = half_length + reach;

    const fs::path folder = output / "fields";
    fs::create_directories(folder);
    std::vector<GridRun> runs;
    auto add_run = [&](std::string name, Coordinates coordinates,
                       std::vector<std::pair<double, double>> ranges) {
      GridRun run;
      run.name = name;
      run.grid = regular_grid(coordinates, std::move(ranges), spacing);
      run.settings = settings;
      run.file = std::make_unique<base::Hdf5Writer>(folder / (name + ".h5"));
      runs.push_back(std::move(run));
    };
    add_run("cross_section", Coordinates::cross_section, {{-across, across}, {-across, across}});
    add_run("profile_y", Coordinates::along_y, {{-along, along}});
    add_run("profile_r", Coordinates::along_line, {{-across, across}});
    if (parameters.volume_grid)
      add_run("volume", Coordinates::volume,
              {{-across, across}, {-along, along}, {-across, across}});

    // The window: from averaging_start, or the second half of a shorter run.
    const double last = snapshots.back().first;
    const double window_start = last >= 2 * averaging_start ? averaging_start : 0.5 * last;
    nlohmann::json per_snapshot = nlohmann::json::array();
    double worst_mass_error = 0;
    base::ProgressReporter reporter("Coarse-graining", static_cast<std::int64_t>(snapshots.size()),
                                    "snapshots", std::cerr, progress);
    for (std::size_t s = 0; s < snapshots.size(); ++s)
      {
        reporter.update(static_cast<std::int64_t>(s));
        const auto &[rotations, path] = snapshots[s];
        const ParticleSnapshot snapshot =
            s == 0 ? first : read_particle_snapshot(path, density, n_classes);
        const std::string group = "snapshot_" + std::to_string(s);
        nlohmann::json entry =
            coarse_grain_snapshot(snapshot, rotations, fs::relative(path, dem_directory).string(),
                                  group, parameters.contact_stress, spacing, window_start, runs);
        if (entry.contains("mass_relative_error"))
          worst_mass_error =
              std::max(worst_mass_error, std::abs(entry["mass_relative_error"].get<double>()));
        per_snapshot.push_back(entry);
      }
    reporter.update(static_cast<std::int64_t>(snapshots.size()));
    reporter.finish();

    nlohmann::json files = nlohmann::json::object();
    nlohmann::json bed_mesh, bed_mesh_3d;
    std::optional<BedRegion> bed;
    for (GridRun &run : runs)
      {
        const CoarseGrainedFields mean = run.average.result();
        const auto rotation_groups = write_averages(run, mean, window_start, last);
        if (run.name == "cross_section")
          {
            bed = find_bed_region(mean, radius);
            bed_mesh = project_onto_bed(parameters, *bed, mean, folder, folder / "cross_section.h5",
                                        run.groups);
          }
        if (run.name == "volume")
          bed_mesh_3d =
              project_onto_bed(parameters, *bed, half_length, mean, folder / "bed3d_average.vtu");
        files[run.name] = (fs::path("fields") / (run.name + ".h5")).string();
        if (run.grid.dimension() > 1)
          {
            write_xdmf(folder / (run.name + ".xdmf"), folder / (run.name + ".h5"), run.grid,
                       n_classes, run.groups);
            write_xdmf(folder / (run.name + "_per_rotation.xdmf"), folder / (run.name + ".h5"),
                       run.grid, n_classes, rotation_groups);
            write_xdmf(folder / (run.name + "_average.xdmf"), folder / (run.name + ".h5"), run.grid,
                       n_classes, {{"average", last}});
          }
        else
          write_profile_csv(folder / (run.name + "_average.csv"), mean,
                            run.name == "profile_y" ? "y" : "r");
      }

    nlohmann::json timing = nlohmann::json::object();
    for (const GridRun &run : runs)
      timing[run.name] = {{"nodes", run.grid.n_nodes()},
                          {"particle_fields_median_s", median(run.particle_seconds)},
                          {"contact_stress_median_s", median(run.contact_seconds)}};
    return {{"kernel", base::to_string(kernel_names, settings.kernel)},
            {"width_m", settings.width},
            {"width_in_mean_diameters", settings.width / mean_diameter},
            {"mean_diameter_m", mean_diameter},
            {"spacing_m", spacing},
            {"slab_half_length_m", settings.slab_half_length},
            {"r_axis_direction_xz", settings.line_direction},
            {"average_from_rotations", window_start},
            {"average_to_rotations", last},
            {"snapshots", per_snapshot},
            {"averaged_snapshots", runs.front().average.size()},
            {"largest_mass_relative_error", worst_mass_error},
            {"timing", timing},
            {"files", files},
            {"bed_mesh", bed_mesh},
            {"bed_mesh_3d", bed_mesh_3d},
            {"wall_seconds", seconds_since(started)}};
  }
} // namespace coupling
