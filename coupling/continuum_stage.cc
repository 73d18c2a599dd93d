#include <coupling/bed_mesh.h>
#include <coupling/coarse_graining_io.h>
#include <coupling/comparison_stage.h>
#include <coupling/continuum_stage.h>
#include <coupling/field_comparison.h>
#include <coupling/inverse_fit.h>

#include <continuum/flowing_layer.h>

#include <base/atomic_file.h>
#include <base/input_error.h>
#include <dem/drum_zones.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

namespace coupling
{
  namespace fs = std::filesystem;
  using dealii::Point;

  void ContinuumParameters::validate() const
  {
    base::require_in_range("Continuum/Layer thickness", layer_thickness, layer_thickness_range);
    base::require_in_range("Continuum/Slope angle", slope_angle, slope_angle_range);
    base::require_in_range("Continuum/Pressure gradient scale", pressure_gradient_scale,
                           pressure_gradient_scale_range);
    base::require_in_range("Continuum/Segregation coefficient", segregation_coefficient,
                           segregation_coefficient_range);
    base::require_in_range("Continuum/Diffusion coefficient", diffusion_coefficient,
                           diffusion_coefficient_range);
    base::require_in_range("Continuum/Minimum diffusivity", minimum_diffusivity,
                           minimum_diffusivity_range);
    base::require_in_range("Continuum/Dimension", dimension, dimension_range);
    base::require_in_range("Continuum/Mesh refinements", mesh_refinements, mesh_refinements_range);
    base::require_in_range("Continuum/Layer refinements", layer_refinements,
                           layer_refinements_range);
    base::require_in_range("Continuum/Axial layers", axial_layers, axial_layers_range);
    base::require_in_range("Continuum/Element degree", element_degree, element_degree_range);
    base::require_in_range("Continuum/Time step", time_step, time_step_range);
    base::require_in_range("Continuum/Rotations", rotations, rotations_range);
    base::require_in_range("Continuum/Output interval", output_interval, output_interval_range);
    base::require_in_range("Continuum/Nonlinear tolerance", nonlinear_tolerance, tolerance_range);
    base::require_in_range("Continuum/Newton forcing term", newton_forcing_term, tolerance_range);
    base::require_in_range("Continuum/Inverse fit maximum runs", inverse_fit_maximum_runs,
                           inverse_fit_maximum_runs_range);
  }

  namespace
  {
    /// Whether the concentrations stayed in [0, 1] within the tolerance of
    /// the SUPG test of docs/continuum.md, and by how much they left it: the
    /// run reports its own over- and undershoots (plain Galerkin's oscillations).
    nlohmann::json bounds_verdict(double lowest, double highest)
    {
      constexpr double tolerance = 1e-3;
      const double undershoot = std::max(0.0, -lowest), overshoot = std::max(0.0, highest - 1);
      return {{"undershoot", undershoot},
              {"overshoot", overshoot},
              {"tolerance", tolerance},
              {"kept", undershoot <= tolerance && overshoot <= tolerance}};
    }

    /// The bed without DEM fields: the segment of the drum whose area is
    /// the filling degree's share of the disk, its surface at the slope
    /// angle, rising towards the side where the wall goes up (-x for a
    /// positive Omega about +y: the normal leans towards +x).
    BedRegion bed_of_the_filling(const ContinuumParameters &parameters,
                                 const ContinuumInputs &inputs)
    {
      BedRegion bed;
      bed.radius = inputs.drum_radius;
      const double beta = parameters.slope_angle * M_PI / 180;
      const double side = inputs.angular_velocity >= 0 ? 1 : -1;
      bed.normal = Point<2>(side * std::sin(beta), std::cos(beta));
      const double R = bed.radius, target = inputs.filling_degree * M_PI * R * R;
      double low = -R, high = R; // the segment's area grows with the offset
      for (int i = 0; i < 100; ++i)
        {
          bed.offset = 0.5 * (low + high);
          (bed.area() < target ? low : high) = bed.offset;
        }
      return bed;
    }

    /// A 2-D function of the cross-section (x, z) as a function of the 3-D
    /// bed (x, y, z) that does not depend on y, or as itself in 2-D.
    template <int dim>
    class OfTheCrossSection : public dealii::Function<dim>
    {
    public:
      explicit OfTheCrossSection(const dealii::Function<2> &section)
          : dealii::Function<dim>(section.n_components)
          , section(section)
      {
      }
      double value(const Point<dim> &p, unsigned int component = 0) const override
      {
        return section.value(Point<2>(p[0], p[dim - 1]), component);
      }

    private:
      const dealii::Function<2> &section;
    };

    /// The mean of a 3-D field over y about a plane of nodes, weighted by the
    /// node's hat over layers of thickness @p layer and cut at the end walls:
    /// the lumped L2 projection along the axis. Interpolation at the planes
    /// would sample a field that varies on the coarse-graining width, which
    /// coarse layers do not resolve; the means keep each class's amount over
    /// the length (the hats sum to 1), and a mixture that sums to 1 still does.
    class AxialHatMean : public dealii::Function<3>
    {
    public:
      AxialHatMean(const dealii::Function<3> &field, double layer, double half_length)
          : dealii::Function<3>(field.n_components)
          , field(field)
          , layer(layer)
          , half_length(half_length)
      {
      }
      double value(const Point<3> &p, unsigned int component = 0) const override
      {
        // The midpoint rule on 64 points, finer than the volume grid for
        // any layer of a few grid spacings.
        constexpr int points = 64;
        double sum = 0, weights = 0;
        for (int i = 0; i < points; ++i)
          {
            const double s = layer * (2.0 * (i + 0.5) / points - 1);
            const double y = p[1] + s;
            if (std::abs(y) > half_length * (1 + 1e-12))
              continue;
            const double weight = 1 - std::abs(s) / layer;
            sum += weight * field.value(Point<3>(p[0], y, p[2]), component);
            weights += weight;
          }
        return sum / weights;
      }

    private:
      const dealii::Function<3> &field;
      double layer, half_length;
    };

    /// The continuum's fields as dem::BedZones reads a number density: the
    /// number density of class k is c_k / v_k, v_k = pi d_k^3 / 6 (the bulk
    /// solid fraction, taken uniform, cancels from every share); in 2-D the
    /// cross-section (x, z), y = 0.
    template <int dim>
    struct FieldNumbers
    {
      const continuum::SegregationProblem<dim> &problem;
      std::vector<double> inverse_volume;

      /// sum_k class_weight_k int f c_k / v_k.
      template <typename F>
      double number(F f, const std::vector<double> &class_weight) const
      {
        const auto integrals = problem.integrate(
            [&f](const Point<dim> &p) { return f(p[0], dim == 3 ? p[1] : 0.0, p[dim - 1]); });
        double total = 0;
        for (std::size_t k = 0; k < integrals.size(); ++k)
          total += class_weight[k] * inverse_volume[k] * integrals[k];
        return total;
      }
    };

    /// Zone D's share and the radial index of the continuum's fields over
    /// time (zones A to C in 3-D), zone D's radius the one that holds half
    /// the bed at the start, as the DEM's observables measure them.
    template <int dim>
    class ZoneShares
    {
    public:
      ZoneShares(const continuum::SegregationProblem<dim> &problem,
                 const std::vector<double> &diameters, double half_length)
          : numbers{problem, dem::numbers_per_solid_volume(diameters)}
          , half_length(half_length)
      {
        radius_d = zones().radius_holding_half();
      }

      nlohmann::json row() const
      {
        const dem::BedZones<FieldNumbers<dim>> now = zones();
        nlohmann::json result = {{"zone_D_share", now.share_within(radius_d)},
                                 {"radial_segregation_index", now.radial_segregation_index()}};
        if (dim == 3)
          {
            const auto shares = now.axial_shares(half_length);
            result["zone_A_share"] = shares[0];
            result["zone_B_share"] = shares[1];
            result["zone_C_share"] = shares[2];
          }
        return result;
      }

      double radius() const { return radius_d; }

    private:
      dem::BedZones<FieldNumbers<dim>> zones() const
      {
        return {numbers, numbers.inverse_volume.size()};
      }

      FieldNumbers<dim> numbers;
      double half_length;
      double radius_d = 0;
    };

    /// Refines the cells of the flowing layer @p levels more times: those
    /// where gammadot at the centre or a vertex exceeds a tenth of its
    /// largest such value (the layer is thin; the bed below turns as a
    /// solid body and needs no resolution).
    template <int dim>
    void refine_the_layer(dealii::Triangulation<dim> &mesh, const dealii::Function<2> &shear,
                          unsigned int levels)
    {
      auto largest_on = [&shear](const auto &cell) {
        auto at = [&shear](const Point<dim> &p) { return shear.value(Point<2>(p[0], p[dim - 1])); };
        double largest = at(cell->center());
        for (const unsigned int v : cell->vertex_indices())
          largest = std::max(largest, at(cell->vertex(v)));
        return largest;
      };
      for (unsigned int level = 0; level < levels; ++level)
        {
          double overall = 0;
          for (const auto &cell : mesh.active_cell_iterators())
            overall = std::max(overall, largest_on(cell));
          for (const auto &cell : mesh.active_cell_iterators())
            if (largest_on(cell) > 0.1 * overall)
              cell->set_refine_flag();
          mesh.execute_coarsening_and_refinement();
        }
    }

    /// The flow and the initial mixture from the DEM's fields or from the
    /// analytic layer, as functions of the cross-section.
    struct SectionFields
    {
      BedRegion bed;
      std::unique_ptr<continuum::FlowingLayer> layer;
      std::unique_ptr<continuum::FlowingLayerField<2>> layer_stream, layer_shear;
      std::unique_ptr<dealii::Triangulation<2>> mesh;
      std::unique_ptr<SolenoidalProjection> projection;
      dealii::Vector<double> psi;
      std::unique_ptr<FieldFunction> dem_stream;
      std::unique_ptr<GridFunction<2>> dem_shear, dem_pressure, initial;
      /// In 3-D, the first snapshot over the drum's length, end walls and all.
      std::unique_ptr<GridFunction<3>> initial_in_volume;
      std::string initial_source = "uniform";

      const dealii::Function<2> &stream() const
      {
        return dem_stream ? static_cast<const dealii::Function<2> &>(*dem_stream) : *layer_stream;
      }
      const dealii::Function<2> &shear() const
      {
        return dem_shear ? static_cast<const dealii::Function<2> &>(*dem_shear) : *layer_shear;
      }
    };

    SectionFields section_fields(const ContinuumParameters &parameters,
                                 const ContinuumInputs &inputs)
    {
      const bool from_dem = parameters.kinematics == KinematicsSource::dem_fields ||
                            parameters.direction == SegregationDirection::pressure_gradient ||
                            parameters.initial_mixture == InitialMixture::first_snapshot;
      if (from_dem && inputs.cross_section.empty())
        throw base::InputError(
            "Continuum/Kinematics = dem fields, Continuum/Direction = pressure gradient and "
            "Continuum/Initial mixture = first snapshot need the coarse-grained DEM fields: run "
            "the DEM first, or give --from a folder with fields/cross_section.h5, or choose "
            "flowing layer, surface normal and uniform");
      SectionFields fields;
      CoarseGrainedFields mean;
      if (from_dem)
        {
          mean = read_coarse_grained_fields(inputs.cross_section, "average");
          fields.bed = find_bed_region(mean, inputs.drum_radius);
        }
      else
        fields.bed = bed_of_the_filling(parameters, inputs);

      if (parameters.kinematics == KinematicsSource::flowing_layer)
        {
          const double L =
              std::sqrt(std::pow(fields.bed.radius, 2) - std::pow(fields.bed.offset, 2));
          fields.layer = std::make_unique<continuum::FlowingLayer>(
              fields.bed.radius, dealii::Tensor<1, 2>(fields.bed.normal), fields.bed.offset,
              inputs.angular_velocity, parameters.layer_thickness * L);
          using Field = continuum::FlowingLayerField<2>;
          fields.layer_stream = std::make_unique<Field>(*fields.layer, Field::stream_function);
          fields.layer_shear = std::make_unique<Field>(*fields.layer, Field::shear_rate);
        }
      else
        {
          // u with nu taken constant, made divergence-free with no flux
          // through the boundary by the stream-function projection.
          fields.dem_shear = std::make_unique<GridFunction<2>>(mean.grid, mean.shear_rate);
          fields.mesh = std::make_unique<dealii::Triangulation<2>>();
          make_bed_mesh(fields.bed, parameters.mesh_refinements, *fields.mesh);
          refine_the_layer(*fields.mesh, *fields.dem_shear, parameters.layer_refinements);
          fields.projection = std::make_unique<SolenoidalProjection>(
              *fields.mesh, static_cast<unsigned int>(parameters.element_degree));
          auto component = [&mean](int a) {
            std::vector<double> values(mean.volume_fraction.size());
            for (std::size_t node = 0; node < values.size(); ++node)
              values[node] = mean.velocity[3 * node + a];
            return GridFunction<2>(mean.grid, values);
          };
          fields.psi = fields.projection->project(component(0), component(2));
          fields.dem_stream = std::make_unique<FieldFunction>(
              fields.projection->dofs(), fields.psi, fields.projection->mapping_of_the_bed());
        }
      if (parameters.direction == SegregationDirection::pressure_gradient)
        fields.dem_pressure = std::make_unique<GridFunction<2>>(mean.grid, mean.pressure);
      if (parameters.initial_mixture != InitialMixture::first_snapshot)
        return fields;
      if (parameters.dimension == 3 && !inputs.volume.empty())
        {
          const CoarseGrainedFields first = read_coarse_grained_fields(inputs.volume, "snapshot_0");
          fields.initial_in_volume = std::make_unique<GridFunction<3>>(
              first.grid, concentrations_of(first), first.n_classes);
          fields.initial_source = "fields/volume.h5, snapshot_0, averaged over the layers";
          return fields;
        }
      const CoarseGrainedFields first =
          read_coarse_grained_fields(inputs.cross_section, "snapshot_0");
      fields.initial =
          std::make_unique<GridFunction<2>>(first.grid, concentrations_of(first), first.n_classes);
      fields.initial_source = "fields/cross_section.h5, snapshot_0";
      return fields;
    }

    /// The solver's parameters for S [m] and A.
    continuum::SegregationParameters model_of(const ContinuumParameters &parameters,
                                              const ContinuumInputs &inputs,
                                              double segregation_length,
                                              double diffusion_coefficient)
    {
      const double period = 2 * M_PI / std::abs(inputs.angular_velocity);
      double mean_diameter = 0;
      for (std::size_t k = 0; k < inputs.diameters.size(); ++k)
        mean_diameter += inputs.volume_shares[k] * inputs.diameters[k];
      continuum::SegregationParameters model;
      model.diameters = inputs.diameters;
      model.closure = parameters.closure;
      // The kinematic fit's profile goes with its S, the case's with the case's.
      model.class_profile = parameters.coefficients != CoefficientSource::case_values &&
                                    !inputs.fitted_class_profile.empty()
                                ? inputs.fitted_class_profile
                                : parameters.class_profile;
      if (model.closure == continuum::SegregationClosure::per_class && model.class_profile.empty())
        throw base::InputError("Continuum/Closure = per class: no class profile, neither a "
                               "kinematic fit's (run the fit stage) nor Continuum/Class "
                               "segregation profile");
      model.segregation_length = segregation_length;
      model.diffusion_coefficient = diffusion_coefficient;
      model.minimum_diffusivity = parameters.minimum_diffusivity * diffusion_coefficient *
                                  std::abs(inputs.angular_velocity) * mean_diameter * mean_diameter;
      model.degree = parameters.element_degree;
      model.stabilisation = parameters.stabilisation;
      model.discontinuity_capturing = parameters.discontinuity_capturing;
      model.time_scheme = parameters.time_scheme;
      model.time_step = parameters.time_step * period;
      // The largest step not above it that divides the DEM's output interval.
      if (inputs.snapshot_time_grid > 0)
        model.time_step = inputs.snapshot_time_grid /
                          std::ceil(inputs.snapshot_time_grid / model.time_step - 1e-9);
      model.nonlinear_tolerance = parameters.nonlinear_tolerance;
      model.newton_forcing_term = parameters.newton_forcing_term;
      return model;
    }

    /// The problem on the bed's mesh with the kinematics and the initial
    /// mixture of @p fields, ready to run.
    template <int dim>
    std::unique_ptr<continuum::SegregationProblem<dim>>
    prepared_problem(const ContinuumParameters &parameters, const ContinuumInputs &inputs,
                     const SectionFields &fields, const continuum::SegregationParameters &model)
    {
      const auto refinements = static_cast<unsigned int>(parameters.mesh_refinements);
      const auto layer_levels = static_cast<unsigned int>(parameters.layer_refinements);
      const auto axial_layers = static_cast<unsigned int>(parameters.axial_layers);
      const BedRegion bed = fields.bed;
      const double half_length = inputs.half_length;
      const dealii::Function<2> &section_shear = fields.shear();
      auto problem = std::make_unique<continuum::SegregationProblem<dim>>(
          model, [&](dealii::Triangulation<dim> &mesh) {
            if constexpr (dim == 2)
              make_bed_mesh(bed, refinements, mesh);
            else
              make_bed_mesh(bed, refinements, half_length, axial_layers, mesh);
            refine_the_layer(mesh, section_shear, layer_levels);
          });

      const OfTheCrossSection<dim> stream(fields.stream()), shear(fields.shear());
      std::unique_ptr<OfTheCrossSection<dim>> pressure;
      continuum::Kinematics<dim> kinematics;
      kinematics.stream_function = &stream;
      kinematics.shear_rate = &shear;
      kinematics.surface_normal[0] = bed.normal[0];
      kinematics.surface_normal[dim - 1] = bed.normal[1];
      if (fields.dem_pressure)
        {
          pressure = std::make_unique<OfTheCrossSection<dim>>(*fields.dem_pressure);
          kinematics.pressure = pressure.get();
          kinematics.pressure_gradient_scale =
              parameters.pressure_gradient_scale * inputs.bulk_density * inputs.gravity;
        }
      problem->set_kinematics(kinematics);
      const dealii::Functions::ConstantFunction<2> uniform(inputs.volume_shares);
      if constexpr (dim == 3)
        if (fields.initial_in_volume)
          {
            const double layer =
                2 * half_length / axial_layers_of(bed, refinements, half_length, axial_layers);
            problem->set_initial_concentrations(
                AxialHatMean(*fields.initial_in_volume, layer, half_length));
            return problem;
          }
      problem->set_initial_concentrations(OfTheCrossSection<dim>(
          fields.initial ? static_cast<const dealii::Function<2> &>(*fields.initial) : uniform));
      return problem;
    }

    template <int dim>
    nlohmann::json run_in(const ContinuumParameters &parameters, const ContinuumInputs &inputs,
                          const fs::path &output, base::ProgressReporter::Style progress,
                          const std::string &label)
    {
      const auto started = std::chrono::steady_clock::now();
      SectionFields fields = section_fields(parameters, inputs);
      const double period = 2 * M_PI / std::abs(inputs.angular_velocity);
      const double d_min = *std::min_element(inputs.diameters.begin(), inputs.diameters.end());
      const bool fitted = parameters.coefficients != CoefficientSource::case_values &&
                          std::isfinite(inputs.fitted_segregation_length);
      const continuum::SegregationParameters model = model_of(
          parameters, inputs,
          fitted ? inputs.fitted_segregation_length : parameters.segregation_coefficient * d_min,
          fitted && std::isfinite(inputs.fitted_diffusion_coefficient)
              ? inputs.fitted_diffusion_coefficient
              : parameters.diffusion_coefficient);
      const BedRegion bed = fields.bed;
      const auto problem_pointer = prepared_problem<dim>(parameters, inputs, fields, model);
      continuum::SegregationProblem<dim> &problem = *problem_pointer;

      const fs::path folder = output / "continuum";
      fs::create_directories(folder);
      // An earlier run's comparison, which this one may not write.
      for (const char *file : {"field_differences.csv", "fields_on_grid.h5"})
        fs::remove(folder / file);
      ZoneShares<dim> zones(problem, inputs.diameters, inputs.half_length);
      const double rotations = parameters.rotations > 0 ? parameters.rotations : inputs.rotations;
      std::ostringstream table;
      table << "rotations,time_s,zone_D_share,radial_segregation_index"
            << (dim == 3 ? ",zone_A_share,zone_B_share,zone_C_share" : "")
            << ",lowest_concentration,highest_concentration,sum_defect\n";
      double worst_sum = 0, lowest = 1, highest = 0;
      nlohmann::json first, last;
      std::string failure;
      auto record = [&] {
        problem.output_results(folder);
        nlohmann::json row = zones.row();
        const auto range = problem.concentration_range();
        const double sum = problem.sum_defect();
        worst_sum = std::max(worst_sum, sum);
        lowest = std::min(lowest, range.first);
        highest = std::max(highest, range.second);
        table << std::setprecision(10) << problem.time() / period << ',' << problem.time() << ','
              << row["zone_D_share"].get<double>() << ','
              << row["radial_segregation_index"].get<double>();
        if (dim == 3)
          for (const char *zone : {"zone_A_share", "zone_B_share", "zone_C_share"})
            table << ',' << row[zone].get<double>();
        table << ',' << range.first << ',' << range.second << ',' << sum << '\n';
        row["rotations"] = problem.time() / period;
        (first.is_null() ? first : last) = row;
      };
      record();
      // Against the DEM's fields at its snapshots where it starts from them.
      std::optional<FieldComparison> comparison;
      if constexpr (dim == 2)
        if (parameters.initial_mixture == InitialMixture::first_snapshot)
          comparison.emplace(inputs.cross_section, rotations, bed, inputs.diameters);
      const auto n_outputs = static_cast<std::int64_t>(
          std::max(1.0, std::ceil(rotations / parameters.output_interval - 1e-9)));
      base::ProgressReporter reporter(label, n_outputs, "outputs", std::cerr,
                                      dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0
                                          ? progress
                                          : base::ProgressReporter::Style::quiet);
      std::int64_t n_done = 0;
      try
        {
          // Outputs every interval and at the end, which need not fall on
          // one; the comparisons at the snapshots between them.
          for (double done = 0; done < rotations - 1e-9;)
            {
              done = std::min(done + parameters.output_interval, rotations);
              if constexpr (dim == 2)
                while (comparison && comparison->next_rotations() <= done + 1e-9)
                  {
                    problem.run(comparison->next_rotations() * period, INFINITY, {});
                    comparison->record(problem,
                                       problem.time() / period - comparison->next_rotations());
                  }
              problem.run(done * period, INFINITY, {});
              record();
              reporter.update(++n_done);
            }
        }
      catch (const continuum::ConvergenceFailure &error)
        {
          failure = error.what();
        }
      reporter.finish();
      if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
        base::write_text_file_atomically(folder / "zone_shares.csv",
                                         [&](std::ostream &out) { out << table.str(); });

      nlohmann::json result = {
          {"dimension", dim},
          {"processes", dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD)},
          {"cells", problem.n_cells()},
          {"dofs_per_class", problem.n_dofs_per_class()},
          {"diameters_m", inputs.diameters},
          {"kinematics", base::to_string(kinematics_source_names, parameters.kinematics)},
          {"initial_mixture", fields.initial_source},
          {"bed",
           {{"slope_angle_from_horizontal_deg", bed.slope_angle()},
            {"surface_offset_m", bed.offset},
            {"area_m2", bed.area()}}},
          {"segregation_length_m", model.segregation_length},
          {"closure", base::to_string(continuum::closure_names, model.closure)},
          {"class_profile", model.class_profile},
          {"coefficients_source", fitted ? inputs.fitted_by : "case"},
          {"diffusion_coefficient_source",
           fitted && std::isfinite(inputs.fitted_diffusion_coefficient) ? inputs.fitted_by
                                                                        : "case"},
          {"diffusion_coefficient", model.diffusion_coefficient},
          {"minimum_diffusivity_m2_per_s", model.minimum_diffusivity},
          {"time_step_s", model.time_step},
          {"rotations", problem.time() / period},
          {"zone_D_radius_m", zones.radius()},
          {"first", first},
          {"last", last},
          {"largest_sum_defect", worst_sum},
          {"lowest_concentration", lowest},
          {"highest_concentration", highest},
          {"bounds", bounds_verdict(lowest, highest)},
          {"largest_cell_peclet_number", problem.largest_cell_peclet_number()},
          {"largest_cell_peclet_number_in_the_layer",
           problem.largest_cell_peclet_number_in_the_layer()},
          {"newton_iterations", problem.n_nonlinear_iterations()},
          {"gmres_iterations", problem.n_linear_iterations()},
          {"files",
           {{"concentrations", "continuum/concentrations.pvd"},
            {"zone_shares", "continuum/zone_shares.csv"}}},
          {"wall_seconds",
           std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count()}};
      if (!failure.empty())
        result["convergence_failure"] = failure;
      if (comparison)
        result["fields_against_dem"] = comparison->write(folder);
      return result;
    }
  } // namespace

  nlohmann::json run_continuum_stage(const ContinuumParameters &parameters,
                                     const ContinuumInputs &inputs, const fs::path &output,
                                     base::ProgressReporter::Style progress,
                                     const std::string &label)
  {
    return parameters.dimension == 3 ? run_in<3>(parameters, inputs, output, progress, label)
                                     : run_in<2>(parameters, inputs, output, progress, label);
  }

  namespace
  {
    /// Makes @p problem's residuals zone D's share and the radial index of
    /// the continuum against the coarse-grained snapshots' (the first one the
    /// start, the later ones the targets), relative to the snapshots' zone D
    /// gain and final index over the fitted span as the comparison measures
    /// them; returns the misfit's definition.
    std::string fit_the_shares(InverseFitProblem &problem,
                               const std::vector<CoarseGrainedFields> &snapshots,
                               const std::vector<double> &rotations, const ContinuumInputs &inputs)
    {
      const std::size_t n = problem.times.size() + 1;
      const ShareSeries dem =
          field_share_series({snapshots.begin(), snapshots.begin() + n},
                             {rotations.begin(), rotations.begin() + n}, inputs.diameters);
      const nlohmann::json own = compare_share_series(dem, dem);
      const double gain = std::abs(own["zone_D_gain_windowed_dem"].get<double>());
      const double index = std::abs(own["radial_index_final_mean_dem"].get<double>());
      if (!(gain > 1e-3 && index > 1e-3))
        throw base::InputError(
            "Continuum/Inverse fit target = shares: the coarse-grained DEM's zone D gain (" +
            std::to_string(gain) + ") or final radial index (" + std::to_string(index) +
            ") is below 0.001, too small to fit relative to; use Inverse fit target = fields");
      problem.observer = [dem, gain, index, &inputs](const continuum::SegregationProblem<2> &c) {
        auto zones = std::make_shared<ZoneShares<2>>(c, inputs.diameters, inputs.half_length);
        return [dem, gain, index, zones](std::size_t i) {
          const nlohmann::json row = zones->row();
          return std::vector<double>{
              (row["zone_D_share"].get<double>() - dem.zone_d[i + 1]) / gain,
              (row["radial_segregation_index"].get<double>() - dem.radial_index[i + 1]) / index};
        };
      };
      return "rms over the snapshots of zone D's share and the radial index, continuum - "
             "coarse-grained DEM, relative to the DEM's zone D gain (" +
             std::to_string(gain) + ") and final mean index (" + std::to_string(index) + ")";
    }
  } // namespace

  nlohmann::json run_inverse_fit(const ContinuumParameters &parameters,
                                 const ContinuumInputs &inputs, double segregation_length,
                                 double diffusion_coefficient,
                                 base::ProgressReporter::Style progress)
  {
    const auto started = std::chrono::steady_clock::now();
    ContinuumParameters section = parameters;
    section.initial_mixture = InitialMixture::first_snapshot;
    const SectionFields fields = section_fields(section, inputs);
    std::vector<double> rotations;
    const std::vector<CoarseGrainedFields> snapshots =
        read_snapshot_fields(inputs.cross_section, &rotations);
    const double period = 2 * M_PI / std::abs(inputs.angular_velocity);
    const double end = parameters.rotations > 0 ? parameters.rotations : inputs.rotations;

    // Every later snapshot within the continuum's rotations is a target.
    InverseFitProblem problem;
    std::vector<std::unique_ptr<GridFunction<2>>> targets;
    for (std::size_t s = 1; s < snapshots.size(); ++s)
      if (rotations[s] - rotations[0] <= end + 1e-9)
        {
          problem.times.push_back((rotations[s] - rotations[0]) * period);
          targets.push_back(std::make_unique<GridFunction<2>>(
              snapshots[s].grid, concentrations_of(snapshots[s]), snapshots[s].n_classes));
          problem.targets.push_back(targets.back().get());
        }
    if (problem.times.empty())
      return {{"skipped", "no snapshot after the first to fit to"}};
    problem.area = fields.bed.area();
    problem.make = [&](double S, double A) {
      return prepared_problem<2>(section, inputs, fields, model_of(section, inputs, S, A));
    };
    std::string misfit_definition = "rms over the bed, the classes and the snapshots of "
                                    "c_k(continuum) - c_k(coarse-grained DEM)";
    if (parameters.inverse_fit_target == InverseFitTarget::shares)
      misfit_definition = fit_the_shares(problem, snapshots, rotations, inputs);
    const auto maximum_runs = static_cast<unsigned int>(parameters.inverse_fit_maximum_runs);
    base::ProgressReporter reporter("Fit: inverse fit", most_continuum_runs(maximum_runs),
                                    "continuum runs", std::cerr, progress);
    std::int64_t runs = 0;
    problem.after_each_run = [&] { reporter.update(++runs); };
    const InverseFit fit =
        fit_inversely(problem, segregation_length, diffusion_coefficient, maximum_runs);
    reporter.finish();
    const double d_min = *std::min_element(inputs.diameters.begin(), inputs.diameters.end());
    // NaN (no interval) goes to JSON as null.
    const auto number = [](double value) {
      return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json();
    };
    return {{"segregation_length_m", fit.segregation_length},
            {"segregation_length_interval_m",
             {number(fit.segregation_length_low), number(fit.segregation_length_high)}},
            {"segregation_coefficient", fit.segregation_length / d_min},
            {"diffusion_coefficient", fit.diffusion_coefficient},
            {"diffusion_coefficient_interval",
             {number(fit.diffusion_coefficient_low), number(fit.diffusion_coefficient_high)}},
            {"correlation_of_ln_s_and_ln_a", number(fit.correlation)},
            {"valley_dlnA_dlnS", number(fit.valley_slope)},
            {"identifiable", fit.identifiable},
            {"interval_note", fit.interval_note},
            {"start",
             {{"segregation_length_m", segregation_length},
              {"diffusion_coefficient", diffusion_coefficient}}},
            {"misfit_at_start", fit.misfit_at_start},
            {"misfit", fit.misfit},
            {"misfit_definition", misfit_definition},
            {"snapshots", problem.times.size()},
            {"continuum_solves", fit.solves},
            {"failed_continuum_solves", fit.failed_solves},
            {"status", fit.status},
            {"wall_seconds",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count()}};
  }
} // namespace coupling
