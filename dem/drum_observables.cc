#include <base/atomic_file.h>
#include <base/physical_constants.h>
#include <dem/drum_observables.h>
#include <dem/drum_zones.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace dem
{
  namespace
  {
    using base::bulk_solid_fraction;
    constexpr int n_force_components = 5; // f_x, f_z, f_r, f_y left, f_y right

    /// The values of @p row in the order of observable_columns().
    std::vector<double> values_of(const ObservableRow &row)
    {
      std::vector<double> values;
      for (const ObservableColumn &column : observable_columns())
        values.push_back(column.get(row));
      return values;
    }

    ObservableRow row_of(const double *values)
    {
      ObservableRow row;
      const auto &columns = observable_columns();
      for (std::size_t a = 0; a < columns.size(); ++a)
        columns[a].set(row, values[a]);
      return row;
    }

    std::string format_rotations(double rotations)
    {
      std::ostringstream text;
      text << rotations;
      return text.str();
    }

    /// The bin of @p value, the ends taking what lies beyond them; a
    /// non-finite value (a state about to be reported as a blow-up) goes to 0.
    int bin_of(double value, double lower, double width, int n)
    {
      if (!std::isfinite(value))
        return 0;
      return std::clamp(static_cast<int>(std::floor((value - lower) / width)), 0, n - 1);
    }

    /// The particles as BedZones reads a number density: each counts once,
    /// weighted by its class's weight.
    struct ParticleNumbers
    {
      const ParticleSet &particles;

      template <typename F>
      double number(F f, const std::vector<double> &class_weight) const
      {
        double sum = 0;
        for (std::size_t i = 0; i < particles.size(); ++i)
          {
            const Vector &x = particles.position[i];
            sum += class_weight[particles.size_class[i]] * f(x.x(), x.y(), x.z());
          }
        return sum;
      }
    };

    double sphere_volume(double radius)
    {
      return 4.0 / 3.0 * M_PI * radius * radius * radius;
    }

    /// Mean and standard deviation from a count, a sum and a sum of squares.
    std::pair<double, double> moments(double count, double sum, double squares)
    {
      if (count == 0)
        return {NAN, NAN};
      const double mean = sum / count;
      return {mean, std::sqrt(std::max(0.0, squares / count - mean * mean))};
    }

    /// A value for a CSV file, NaN always as "nan" (never "-nan").
    struct Number
    {
      double value;
    };
    std::ostream &operator<<(std::ostream &out, Number number)
    {
      return std::isnan(number.value) ? out << "nan" : out << number.value;
    }

    template <typename Rows>
    void write_csv(const std::filesystem::path &path, const std::string &header, Rows &&rows)
    {
      base::write_text_file_atomically(path, [&](std::ostream &out) {
        out << header << '\n' << std::setprecision(10);
        rows(out);
      });
    }
  } // namespace

  namespace
  {
    template <double ObservableRow::*member>
    ObservableColumn column(const char *header, const char *json_key)
    {
      return {header, json_key, [](const ObservableRow &row) { return row.*member; },
              [](ObservableRow &row, double value) { row.*member = value; }};
    }

    template <int zone>
    ObservableColumn axial_column(const char *header, const char *json_key)
    {
      return {header, json_key, [](const ObservableRow &row) { return row.axial_share[zone]; },
              [](ObservableRow &row, double value) { row.axial_share[zone] = value; }};
    }
  } // namespace

  const std::vector<ObservableColumn> &observable_columns()
  {
    using R = ObservableRow;
    static const std::vector<ObservableColumn> columns{
        {"step", nullptr, [](const R &row) { return double(row.step); },
         [](R &row, double value) { row.step = std::llround(value); }},
        column<&R::time>("time [s]", nullptr),
        column<&R::rotations>("rotations [1]", "rotations"),
        column<&R::beta_from_vertical>("beta from vertical [deg]", "beta_from_vertical_deg"),
        column<&R::beta_from_horizontal>("beta from horizontal [deg]", "beta_from_horizontal_deg"),
        column<&R::surface_rms_deviation>("surface rms deviation [d_max]",
                                          "surface_rms_deviation_d_max"),
        column<&R::surface_largest_deviation>("surface largest deviation [d_max]", nullptr),
        column<&R::active_share>("active share n+ [1]", "active_share"),
        column<&R::passive_share>("passive share n- [1]", "passive_share"),
        axial_column<0>("zone A [1]", "zone_A_share"),
        axial_column<1>("zone B [1]", "zone_B_share"),
        axial_column<2>("zone C [1]", "zone_C_share"),
        column<&R::radial_share>("zone D [1]", "zone_D_share"),
        column<&R::lacey_index>("Lacey index [1]", "lacey_index"),
        column<&R::relative_standard_deviation>("relative standard deviation [1]",
                                                "relative_standard_deviation"),
        column<&R::danckwerts_intensity>("Danckwerts intensity [1]", "danckwerts_intensity"),
        column<&R::mixing_cell_size>("mixing cell size [m]", nullptr),
        column<&R::mixing_cell_particles>("particles per mixing cell [1]",
                                          "particles_per_mixing_cell"),
        column<&R::radial_segregation_index>("radial segregation index [1]",
                                             "radial_segregation_index"),
        column<&R::centroid_x>("centroid x [m]", nullptr),
        column<&R::centroid_z>("centroid z [m]", nullptr),
    };
    return columns;
  }

  DrumObservables::DrumObservables(const DrumGeometry &geometry, const SizeClasses &classes,
                                   const ObservableParameters &parameters, double rotations)
      : geometry(geometry)
      , classes(classes)
      , parameters(parameters)
      , d_max(classes.diameter.back())
      , bin(parameters.bin_size * d_max)
  {
    cell_size = parameters.mixing_cell_size * d_max;
    averaging_from =
        rotations >= 2 * parameters.averaging_start ? parameters.averaging_start : 0.5 * rotations;

    const double radius = 0.5 * geometry.diameter;
    nx = nz = std::max(1, static_cast<int>(std::ceil(2 * radius / bin)));
    ny = std::max(1, static_cast<int>(std::ceil(geometry.length / bin)));
    n_profile_y = std::max(10, ny);
    n_profile_r = std::max(10, nx);
    velocity_xz.assign(std::size_t(nx) * nz * 4, 0.0);
    velocity_yz.assign(std::size_t(ny) * nz * 4, 0.0);
    force_sums.assign(classes.diameter.size() * n_force_components * 3, 0.0);
    profile_y.assign(std::size_t(n_profile_y) * 2, 0.0);
    profile_r.assign(std::size_t(n_profile_r) * 2, 0.0);
  }

  void DrumObservables::begin_turning(const ParticleSet &particles)
  {
    const std::size_t n = particles.size();
    const ParticleNumbers numbers{particles};
    const BedZones<ParticleNumbers> zones(numbers, classes.diameter.size());
    const double cx = zones.centroid_x(), cz = zones.centroid_z();
    std::vector<double> distance(n);
    double squares = 0;
    for (std::size_t i = 0; i < n; ++i)
      {
        distance[i] = zones.distance(particles.position[i].x(), particles.position[i].z());
        squares += distance[i] * distance[i] / n;
      }
    // The radius holding half the bed, for a finite sample its median distance.
    std::nth_element(distance.begin(), distance.begin() + n / 2, distance.end());
    radius_d = distance[n / 2];

    // Four starting points half the bed's radius of gyration from its
    // centroid, left, right, below and above, in the middle plane y = 0.
    const double offset = 0.5 * std::sqrt(squares);
    const std::array<Vector, 4> points{Vector(cx - offset, 0, cz), Vector(cx + offset, 0, cz),
                                       Vector(cx, 0, cz - offset), Vector(cx, 0, cz + offset)};
    tracked.clear();
    tracked_class.clear();
    tracked_diameter.clear();
    tracked_start.clear();
    for (const int size_class : {0, static_cast<int>(classes.diameter.size()) - 1})
      for (std::size_t start = 0; start < points.size(); ++start)
        {
          const Vector &point = points[start];
          std::int64_t nearest = -1;
          double best = INFINITY;
          for (std::size_t i = 0; i < n; ++i)
            if (particles.size_class[i] == size_class &&
                (particles.position[i] - point).squaredNorm() < best)
              {
                best = (particles.position[i] - point).squaredNorm();
                nearest = static_cast<std::int64_t>(i);
              }
          if (nearest < 0) // a class without particles
            continue;
          tracked.push_back(nearest);
          tracked_class.push_back(size_class);
          tracked_diameter.push_back(2 * particles.radius[nearest]);
          tracked_start.push_back(static_cast<std::int64_t>(start));
        }
  }

  DrumObservables::Surface
  DrumObservables::fit_free_surface(const ParticleSet &particles,
                                    const std::vector<int> &contacts_per_particle) const
  {
    // The top of the bed in each column of the X-Z plane: the highest
    // particle top among particles touching another particle (a particle in
    // flight, or on an end wall alone, is not the surface).
    // Columns half a bin wide: even a small drum has enough of them to fit.
    const double radius = 0.5 * geometry.diameter;
    const double width = 0.5 * bin;
    const int n_columns = 2 * nx;
    std::vector<double> top(n_columns, -INFINITY);
    for (std::size_t i = 0; i < particles.size(); ++i)
      if (contacts_per_particle[i] > 0)
        {
          const int column = bin_of(particles.position[i].x(), -radius, width, n_columns);
          top[column] = std::max(top[column], particles.position[i].z() + particles.radius[i]);
        }
    int first = n_columns, last = -1;
    for (int c = 0; c < n_columns; ++c)
      if (std::isfinite(top[c]))
        {
          first = std::min(first, c);
          last = c;
        }
    Surface surface;
    if (last - first < 2)
      return surface;
    auto centre = [&](int c) { return -radius + (c + 0.5) * width; };
    const double middle = 0.5 * (centre(first) + centre(last));
    const double extent = centre(last) - centre(first);
    auto within = [&](int c, double share) {
      return std::isfinite(top[c]) && std::abs(centre(c) - middle) <= 0.5 * share * extent;
    };

    // Least squares z = intercept + slope x over the middle part.
    double n = 0, sx = 0, sz = 0, sxx = 0, sxz = 0;
    for (int c = first; c <= last; ++c)
      if (within(c, parameters.surface_fit_share))
        {
          const double x = centre(c);
          n += 1;
          sx += x;
          sz += top[c];
          sxx += x * x;
          sxz += x * top[c];
        }
    if (n < 3)
      return surface;
    surface.slope = (n * sxz - sx * sz) / (n * sxx - sx * sx);
    surface.intercept = (sz - surface.slope * sx) / n;
    double squares = 0, largest = 0;
    for (int c = first; c <= last; ++c)
      {
        const double deviation = top[c] - surface.intercept - surface.slope * centre(c);
        if (within(c, parameters.surface_fit_share))
          squares += deviation * deviation / n;
        // The largest over all but the ends, where the bed meets the wall.
        if (within(c, 0.9))
          largest = std::max(largest, std::abs(deviation));
      }
    surface.rms_deviation = std::sqrt(squares) / d_max;
    surface.largest_deviation = largest / d_max;
    return surface;
  }

  void DrumObservables::mixing_indices(const ParticleSet &particles, ObservableRow &row) const
  {
    // The volume fraction c of small particles among the small and large ones
    // in cubic cells over the drum's bounding box.
    const double radius = 0.5 * geometry.diameter;
    const double half_length = 0.5 * geometry.length;
    const int cx = std::max(1, static_cast<int>(std::ceil(2 * radius / cell_size)));
    const int cy = std::max(1, static_cast<int>(std::ceil(2 * half_length / cell_size)));
    std::vector<double> count(std::size_t(cx) * cy * cx, 0), volume(count.size(), 0),
        small(count.size(), 0), n_small(count.size(), 0), n_large(count.size(), 0),
        solid(count.size(), 0);
    for (std::size_t i = 0; i < particles.size(); ++i)
      {
        const Vector &x = particles.position[i];
        const std::size_t cell = bin_of(x.x(), -radius, cell_size, cx) +
                                 cx * (bin_of(x.y(), -half_length, cell_size, cy) +
                                       std::size_t(cy) * bin_of(x.z(), -radius, cell_size, cx));
        count[cell] += 1;
        solid[cell] += sphere_volume(particles.radius[i]);
        const SizeSide side = size_side(particles.size_class[i], classes.diameter.size());
        if (side == SizeSide::middle)
          continue;
        const double v = sphere_volume(particles.radius[i]);
        volume[cell] += v;
        (side == SizeSide::small ? n_small : n_large)[cell] += 1;
        if (side == SizeSide::small)
          small[cell] += v;
      }
    double n_cells = 0, particles_in_cells = 0, small_volume = 0, total_volume = 0;
    double small_particles = 0, large_particles = 0;
    // At least half the solid volume of a cell inside the bed.
    const double fewest = 0.5 * bulk_solid_fraction * std::pow(cell_size, 3);
    auto used = [&](std::size_t c) { return solid[c] >= fewest && volume[c] > 0; };
    for (std::size_t c = 0; c < count.size(); ++c)
      if (used(c))
        {
          n_cells += 1;
          particles_in_cells += count[c];
          small_volume += small[c];
          total_volume += volume[c];
          small_particles += n_small[c];
          large_particles += n_large[c];
        }
    row.lacey_index = row.relative_standard_deviation = row.danckwerts_intensity = NAN;
    row.mixing_cell_particles = n_cells > 0 ? particles_in_cells / n_cells : 0;
    const double p = n_cells > 0 ? small_volume / total_volume : 0;
    if (n_cells < 2 || p <= 0 || p >= 1)
      return;
    // The variance weighted by the cells' solid volume, about the same
    // weighted mean p: cells that each hold one kind only give p(1-p).
    double variance = 0;
    for (std::size_t c = 0; c < count.size(); ++c)
      if (used(c))
        variance += volume[c] * std::pow(small[c] / volume[c] - p, 2) / total_volume;
    // Lacey: between the segregated variance p(1-p) and that of a random
    // mixture, which for particles of two volumes v_s, v_l is
    // p(1-p) (p v_l + (1-p) v_s) / V, V the solid volume of a cell (Poole,
    // Taylor & Wall, Trans. Inst. Chem. Eng. 42 (1964) T305); for one volume
    // it is p(1-p) / n.
    const double segregated = p * (1 - p);
    const double mean_small = small_volume / small_particles;
    const double mean_large = (total_volume - small_volume) / large_particles;
    const double random =
        segregated * (p * mean_large + (1 - p) * mean_small) / (total_volume / n_cells);
    row.lacey_index = (segregated - variance) / (segregated - random);
    row.relative_standard_deviation = std::sqrt(variance) / p;
    row.danckwerts_intensity = variance / segregated;
  }

  const ObservableRow &DrumObservables::sample(const Simulation &simulation, double rotations)
  {
    return sample(simulation.particles(), simulation.contacts(), simulation.step_count(),
                  simulation.time(), rotations, true);
  }

  const ObservableRow &
  DrumObservables::sample(const ParticleSet &particles,
                          const std::vector<Simulation::ContactRecord> &contacts, std::int64_t step,
                          double time, double rotations, bool forces_known)
  {
    const std::size_t n = particles.size();

    // Each particle's count of particle contacts, contact force and virial.
    std::vector<int> contact_count(n, 0);
    std::vector<Vector> contact_force(n, Vector::Zero());
    std::vector<Eigen::Matrix3d> virial(n, Eigen::Matrix3d::Zero());
    for (const auto &contact : contacts)
      {
        const std::uint32_t i = contact.i;
        contact_count[i] += contact.j >= 0;
        contact_force[i] += contact.force;
        virial[i] += (particles.position[i] - contact.point) * contact.force.transpose();
        if (contact.j >= 0)
          {
            const std::uint32_t j = static_cast<std::uint32_t>(contact.j);
            ++contact_count[j];
            contact_force[j] -= contact.force;
            // j's centre through the periodic image that touches i.
            const Vector centre_j = particles.position[i] - contact.branch;
            virial[j] -= (centre_j - contact.point) * contact.force.transpose();
          }
      }

    ObservableRow row;
    row.step = step;
    row.time = time;
    row.mixing_cell_size = cell_size;
    row.rotations = rotations;

    const Surface surface = fit_free_surface(particles, contact_count);
    const double beta = std::atan(-surface.slope) * 180 / M_PI;
    row.beta_from_horizontal = beta;
    row.beta_from_vertical = 90 - beta;
    row.surface_rms_deviation = surface.rms_deviation;
    row.surface_largest_deviation = surface.largest_deviation;

    // Down-slope along the surface, in X-Z.
    const double norm = std::hypot(1.0, surface.slope);
    const double sign = surface.slope > 0 ? -1 : 1;
    const double tx = sign / norm, tz = sign * surface.slope / norm;
    double active = 0;
    for (std::size_t i = 0; i < n; ++i)
      active += particles.velocity[i].x() * tx + particles.velocity[i].z() * tz > 0;
    row.active_share = std::isfinite(surface.slope) ? active / n : NAN;
    row.passive_share = std::isfinite(surface.slope) ? 1 - row.active_share : NAN;

    const ParticleNumbers numbers{particles};
    const BedZones<ParticleNumbers> zones(numbers, classes.diameter.size());
    row.centroid_x = zones.centroid_x();
    row.centroid_z = zones.centroid_z();
    row.axial_share = zones.axial_shares(0.5 * geometry.length);
    row.radial_share = zones.share_within(radius_d);
    row.radial_segregation_index = zones.radial_segregation_index();
    mixing_indices(particles, row);

    trajectory.push_back(rotations);
    for (const std::int64_t i : tracked)
      for (int a = 0; a < 3; ++a)
        trajectory.push_back(particles.position[i][a]);

    if (rotations >= averaging_from)
      accumulate_window(particles, surface, contact_force, virial, forces_known);
    series.push_back(row);
    return series.back();
  }

  void DrumObservables::accumulate_window(const ParticleSet &particles, const Surface &surface,
                                          const std::vector<Vector> &contact_force,
                                          const std::vector<Eigen::Matrix3d> &virial,
                                          bool forces_known)
  {
    const double radius = 0.5 * geometry.diameter;
    const double half_length = 0.5 * geometry.length;
    // The r axis of the seed's Fig. 4: through the drum's axis, normal to
    // the free surface, pointing into the bed; s along the surface.
    const bool has_surface = std::isfinite(surface.slope);
    const double norm = std::hypot(1.0, surface.slope);
    const double ex = surface.slope / norm, ez = -1 / norm;
    const Vector radial(ex, 0, ez);

    for (std::size_t i = 0; i < particles.size(); ++i)
      {
        const Vector &x = particles.position[i];
        const Vector &v = particles.velocity[i];
        auto add_velocity = [&](std::vector<double> &grid, std::size_t cell) {
          grid[4 * cell] += 1;
          for (int a = 0; a < 3; ++a)
            grid[4 * cell + 1 + a] += v[a];
        };
        const int iz = bin_of(x.z(), -radius, bin, nz);
        add_velocity(velocity_xz, bin_of(x.x(), -radius, bin, nx) + std::size_t(nx) * iz);
        if (std::abs(x.x()) < bin)
          add_velocity(velocity_yz, bin_of(x.y(), -half_length, bin, ny) + std::size_t(ny) * iz);
        if (!forces_known)
          continue;

        const Vector &f = contact_force[i];
        const double theta = std::atan2(x.z(), x.x());
        const std::array<double, n_force_components> component{
            f.x(), f.z(), f.x() * std::cos(theta) + f.z() * std::sin(theta), f.y(), f.y()};
        const std::size_t k = static_cast<std::size_t>(particles.size_class[i]);
        for (int c = 0; c < n_force_components; ++c)
          {
            // f_y counts on its own half only.
            if ((c == 3 && x.y() >= 0) || (c == 4 && x.y() < 0))
              continue;
            double *sums = &force_sums[(k * n_force_components + c) * 3];
            sums[0] += 1;
            sums[1] += component[c];
            sums[2] += component[c] * component[c];
          }

        const double bulk_volume = sphere_volume(particles.radius[i]) / bulk_solid_fraction;
        const int iy = bin_of(x.y(), -half_length, 2 * half_length / n_profile_y, n_profile_y);
        profile_y[2 * iy] += virial[i](1, 1);
        profile_y[2 * iy + 1] += bulk_volume;
        const double s = (x.x() * -ez + x.z() * ex); // along the surface
        if (has_surface && std::abs(s) < 0.25 * radius)
          {
            const int ir = bin_of(x.dot(radial), -radius, 2 * radius / n_profile_r, n_profile_r);
            profile_r[2 * ir] += radial.dot(virial[i] * radial);
            profile_r[2 * ir + 1] += bulk_volume;
          }
      }
  }

  ObservableRow DrumObservables::window_average() const
  {
    const std::size_t n_row_values = observable_columns().size();
    std::vector<double> sum(n_row_values, 0.0), count(n_row_values, 0.0);
    for (const auto &row : series)
      if (row.rotations >= averaging_from)
        {
          const std::vector<double> values = values_of(row);
          for (std::size_t a = 0; a < n_row_values; ++a)
            if (std::isfinite(values[a]))
              {
                sum[a] += values[a];
                count[a] += 1;
              }
        }
    for (std::size_t a = 0; a < n_row_values; ++a)
      sum[a] = count[a] > 0 ? sum[a] / count[a] : NAN;
    return row_of(sum.data());
  }

  DrumObservables::Spread DrumObservables::window_spread() const
  {
    Spread spread{0, INFINITY, -INFINITY, 0, INFINITY, -INFINITY, 0};
    const ObservableRow mean = window_average();
    for (const auto &row : series)
      if (row.rotations >= averaging_from && std::isfinite(row.beta_from_vertical))
        {
          spread.beta_deviation += std::pow(row.beta_from_vertical - mean.beta_from_vertical, 2);
          spread.active_deviation += std::pow(row.active_share - mean.active_share, 2);
          spread.beta_min = std::min(spread.beta_min, row.beta_from_vertical);
          spread.beta_max = std::max(spread.beta_max, row.beta_from_vertical);
          spread.active_min = std::min(spread.active_min, row.active_share);
          spread.active_max = std::max(spread.active_max, row.active_share);
          ++spread.samples;
        }
    spread.beta_deviation =
        std::sqrt(spread.beta_deviation / std::max<std::int64_t>(1, spread.samples));
    spread.active_deviation =
        std::sqrt(spread.active_deviation / std::max<std::int64_t>(1, spread.samples));
    return spread;
  }

  std::vector<ClassForces> DrumObservables::class_forces() const
  {
    std::vector<ClassForces> result;
    for (std::size_t k = 0; k < classes.diameter.size(); ++k)
      {
        ClassForces forces{classes.representative(k), {}, {}, 0};
        for (int c = 0; c < n_force_components; ++c)
          {
            const double *sums = &force_sums[(k * n_force_components + c) * 3];
            std::tie(forces.mean[c], forces.deviation[c]) = moments(sums[0], sums[1], sums[2]);
          }
        forces.samples = std::llround(force_sums[k * n_force_components * 3]);
        result.push_back(forces);
      }
    return result;
  }

  void DrumObservables::write_files(const std::filesystem::path &directory) const
  {
    std::string header = "#";
    for (const ObservableColumn &column : observable_columns())
      header += std::string(header.size() > 1 ? ", " : " ") + column.header;
    write_csv(directory / "observables.csv", header, [&](std::ostream &out) {
      for (const auto &row : series)
        {
          const std::vector<double> values = values_of(row);
          out << row.step;
          for (std::size_t a = 1; a < values.size(); ++a)
            out << ", " << Number{values[a]};
          out << '\n';
        }
    });

    write_csv(directory / "trajectories.csv",
              "# rotations [1], particle, size class, diameter [m], start point (0 left; 1 right; "
              "2 below; 3 above the centroid), x [m], y [m], z [m]",
              [&](std::ostream &out) {
                const std::size_t per_sample = 1 + 3 * tracked.size();
                for (std::size_t s = 0; s + per_sample <= trajectory.size(); s += per_sample)
                  for (std::size_t t = 0; t < tracked.size(); ++t)
                    {
                      out << trajectory[s] << ", " << tracked[t] << ", " << tracked_class[t] << ", "
                          << tracked_diameter[t] << ", " << tracked_start[t];
                      for (int a = 0; a < 3; ++a)
                        out << ", " << trajectory[s + 1 + 3 * t + a];
                      out << '\n';
                    }
              });

    write_csv(directory / "forces_by_diameter.csv",
              "# diameter [m], samples, f_x mean [N], f_x deviation [N], f_z mean [N], f_z "
              "deviation [N], f_r mean [N], f_r deviation [N], f_y left mean [N], f_y left "
              "deviation [N], f_y right mean [N], f_y right deviation [N]",
              [&](std::ostream &out) {
                for (const auto &forces : class_forces())
                  {
                    out << forces.diameter << ", " << forces.samples;
                    for (int c = 0; c < n_force_components; ++c)
                      out << ", " << Number{forces.mean[c]} << ", " << Number{forces.deviation[c]};
                    out << '\n';
                  }
              });

    auto write_profile = [&](const std::string &name, const std::string &header,
                             const std::vector<double> &profile, int n_bins, double lower,
                             double width, double scale) {
      write_csv(directory / name, header, [&](std::ostream &out) {
        for (int b = 0; b < n_bins; ++b)
          out << (lower + (b + 0.5) * width) / scale << ", "
              << Number{profile[2 * b + 1] > 0 ? profile[2 * b] / profile[2 * b + 1] : NAN} << ", "
              << profile[2 * b + 1] << '\n';
      });
    };
    const double radius = 0.5 * geometry.diameter;
    const double half_length = 0.5 * geometry.length;
    write_profile("stress_yy_profile.csv",
                  "# y/L [1], sigma_yy [Pa], bed volume sampled [m^3] (time-averaged from N_r = " +
                      format_rotations(averaging_from) + ")",
                  profile_y, n_profile_y, -half_length, 2 * half_length / n_profile_y, half_length);
    write_profile("stress_rr_profile.csv",
                  "# r/R_c [1] (normal to the free surface; into the bed), sigma_rr [Pa], bed "
                  "volume sampled [m^3] (time-averaged from N_r = " +
                      format_rotations(averaging_from) + ")",
                  profile_r, n_profile_r, -radius, 2 * radius / n_profile_r, radius);

    base::Hdf5Writer fields(directory / "velocity_fields.h5");
    auto write_plane = [&](const std::string &plane, const std::vector<double> &grid, int n_first,
                           double first_lower) {
      std::vector<double> count, velocity;
      for (std::size_t cell = 0; cell < grid.size() / 4; ++cell)
        {
          count.push_back(grid[4 * cell]);
          for (int a = 0; a < 3; ++a)
            velocity.push_back(grid[4 * cell] > 0 ? grid[4 * cell + 1 + a] / grid[4 * cell] : NAN);
        }
      const std::size_t rows = grid.size() / 4 / n_first;
      fields.write(plane + "/velocity", velocity, {rows, std::size_t(n_first), 3});
      fields.write(plane + "/samples", count, {rows, std::size_t(n_first)});
      std::vector<double> first, z;
      for (int b = 0; b < n_first; ++b)
        first.push_back(first_lower + (b + 0.5) * bin);
      for (std::size_t b = 0; b < rows; ++b)
        z.push_back(-radius + (b + 0.5) * bin);
      fields.write(plane + (plane == "xz" ? "/x" : "/y"), first);
      fields.write(plane + "/z", z);
    };
    write_plane("xz", velocity_xz, nx, -radius);
    write_plane("yz", velocity_yz, ny, -half_length);
    fields.write_attribute("/", "description",
                           std::string("time-averaged particle velocity [m/s] per bin, lab "
                                       "frame: xz over the whole length, yz in the slab "
                                       "|x| < bin; rows along z"));
    fields.write_attribute("/", "bin_size_m", bin);
    fields.write_attribute("/", "averaging_from_rotations", averaging_from);
    fields.commit();
  }

  void DrumObservables::write_checkpoint(base::Hdf5Writer &file, const std::string &group) const
  {
    std::vector<double> rows;
    for (const auto &row : series)
      for (double value : values_of(row))
        rows.push_back(value);
    file.write(group + "/rows", rows, {series.size(), observable_columns().size()});
    file.write(group + "/trajectory", trajectory);
    file.write(group + "/tracked", tracked);
    file.write(group + "/tracked_class", tracked_class);
    file.write(group + "/tracked_diameter", tracked_diameter);
    file.write(group + "/tracked_start", tracked_start);
    file.write(group + "/zone_d_radius", std::vector<double>{radius_d});
    file.write(group + "/velocity_xz", velocity_xz);
    file.write(group + "/velocity_yz", velocity_yz);
    file.write(group + "/force_sums", force_sums);
    file.write(group + "/profile_y", profile_y);
    file.write(group + "/profile_r", profile_r);
  }

  void DrumObservables::read_checkpoint(const base::Hdf5Reader &file, const std::string &group)
  {
    auto same_size = [&](const std::string &name, std::vector<double> &target) {
      std::vector<double> values = file.read<double>(group + "/" + name).values;
      if (values.size() != target.size())
        throw std::runtime_error("the observables' " + name + " do not fit these parameters");
      target = std::move(values);
    };
    const std::vector<double> rows = file.read<double>(group + "/rows").values;
    series.clear();
    const std::size_t n_row_values = observable_columns().size();
    for (std::size_t r = 0; r + n_row_values <= rows.size(); r += n_row_values)
      series.push_back(row_of(&rows[r]));
    trajectory = file.read<double>(group + "/trajectory").values;
    tracked = file.read<std::int64_t>(group + "/tracked").values;
    tracked_class = file.read<std::int64_t>(group + "/tracked_class").values;
    tracked_diameter = file.read<double>(group + "/tracked_diameter").values;
    tracked_start = file.read<std::int64_t>(group + "/tracked_start").values;
    radius_d = file.read<double>(group + "/zone_d_radius").values.at(0);
    same_size("velocity_xz", velocity_xz);
    same_size("velocity_yz", velocity_yz);
    same_size("force_sums", force_sums);
    same_size("profile_y", profile_y);
    same_size("profile_r", profile_r);
  }
} // namespace dem
