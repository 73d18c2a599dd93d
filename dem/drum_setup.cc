#include <base/atomic_file.h>
#include <base/input_error.h>
#include <base/physical_constants.h>
#include <base/range.h>
#include <dem/drum_setup.h>
#include <dem/lammps_data.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace dem
{
  namespace
  {
    constexpr double gravity = base::standard_gravity;
    using base::bulk_solid_fraction;
  } // namespace

  SizeClasses discrete_size_classes(const SampleParameters &sample)
  {
    SizeClasses classes;
    const auto n = sample.n_size_classes;
    const double d_min = sample.minimum_diameter;
    const double d_max = sample.size_ratio * d_min;
    double weight_sum = 0;
    for (std::int64_t k = 0; k < n; ++k)
      {
        const double d = n == 1 ? d_min : d_min + (d_max - d_min) * k / (n - 1);
        classes.diameter.push_back(d);
        classes.number_fraction.push_back(std::pow(d, -3));
        weight_sum += classes.number_fraction.back();
      }
    // Largest remainders: the counts sum to N_p exactly.
    std::vector<double> remainder(n);
    std::int64_t assigned = 0;
    for (std::int64_t k = 0; k < n; ++k)
      {
        classes.number_fraction[k] /= weight_sum;
        const double exact = classes.number_fraction[k] * sample.n_particles;
        classes.count.push_back(static_cast<std::int64_t>(std::floor(exact)));
        remainder[k] = exact - classes.count[k];
        assigned += classes.count[k];
      }
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return remainder[a] > remainder[b]; });
    for (std::size_t k = 0; assigned < sample.n_particles; ++k, ++assigned)
      ++classes.count[order[k % n]];
    classes.lower_edge = classes.diameter;
    return classes;
  }

  SampleSizes sample_sizes(const SampleParameters &sample, std::mt19937_64 &random)
  {
    SampleSizes sizes;
    sizes.distribution = sample.size_distribution;
    // One size (alpha = 1) has nothing to draw.
    if (sample.size_distribution == SizeDistribution::discrete || sample.size_ratio == 1)
      {
        sizes.classes = discrete_size_classes(sample);
        for (std::size_t k = 0; k < sizes.classes.diameter.size(); ++k)
          sizes.diameters.emplace_back(sizes.classes.count[k], sizes.classes.diameter[k]);
        return sizes;
      }
    const auto n = static_cast<std::size_t>(sample.n_size_classes);
    const double d_min = sample.minimum_diameter;
    const double d_max = sample.size_ratio * d_min;
    const double width = (d_max - d_min) / n;
    auto distribution = [&](double d) {
      return (std::pow(d_min, -2) - std::pow(d, -2)) / (std::pow(d_min, -2) - std::pow(d_max, -2));
    };
    SizeClasses &classes = sizes.classes;
    for (std::size_t k = 0; k < n; ++k)
      {
        classes.lower_edge.push_back(d_min + k * width);
        classes.diameter.push_back(k + 1 == n ? d_max : d_min + (k + 1) * width);
        classes.number_fraction.push_back(distribution(classes.diameter[k]) -
                                          distribution(classes.lower_edge[k]));
      }
    classes.count.assign(n, 0);
    sizes.diameters.resize(n);
    std::uniform_real_distribution<double> uniform(0, 1);
    for (std::int64_t i = 0; i < sample.n_particles; ++i)
      {
        const double u = uniform(random);
        const double d = std::clamp(
            std::pow(std::pow(d_min, -2) - u * (std::pow(d_min, -2) - std::pow(d_max, -2)), -0.5),
            d_min, d_max);
        const auto k = std::min(n - 1, static_cast<std::size_t>((d - d_min) / width));
        ++classes.count[k];
        sizes.diameters[k].push_back(d);
      }
    return sizes;
  }

  std::vector<SampleDistributionRow> sample_distribution(const SizeClasses &classes,
                                                         const ParticleSet &particles)
  {
    const std::size_t n_classes = classes.diameter.size();
    std::vector<std::int64_t> count(n_classes, 0);
    std::vector<double> volume(n_classes, 0);
    for (std::size_t i = 0; i < particles.size(); ++i)
      {
        const auto k = static_cast<std::size_t>(particles.size_class[i]);
        ++count[k];
        volume[k] += std::pow(particles.radius[i], 3);
      }
    const double total_volume = std::accumulate(volume.begin(), volume.end(), 0.0);
    const double d_min = classes.lower_edge.front();
    const double d_max = classes.diameter.back();
    std::vector<SampleDistributionRow> rows;
    double cumulative = 0;
    for (std::size_t k = 0; k < n_classes; ++k)
      {
        cumulative += volume[k];
        const double d = classes.diameter[k];
        rows.push_back({d, count[k], double(count[k]) / particles.size(),
                        classes.number_fraction[k], cumulative / total_volume,
                        double(k + 1) / n_classes,
                        d_max > d_min ? (d - d_min) / (d_max - d_min) : 1.0});
      }
    return rows;
  }

  void write_sample_distribution(const std::filesystem::path &file,
                                 const std::vector<SampleDistributionRow> &rows)
  {
    base::write_text_file_atomically(file, [&](std::ostream &out) {
      out << "diameter_m,count,number_fraction,number_fraction_eq4,"
             "cumulative_volume_fraction,cumulative_volume_fraction_eq4,"
             "cumulative_volume_fraction_continuous\n";
      out.precision(17);
      for (const auto &row : rows)
        out << row.diameter << ',' << row.count << ',' << row.number_fraction << ','
            << row.number_fraction_eq4 << ',' << row.cumulative_volume_fraction << ','
            << row.cumulative_volume_fraction_eq4 << ','
            << row.cumulative_volume_fraction_continuous << '\n';
    });
  }

  DrumGeometry drum_geometry(const SampleParameters &sample, const DrumParameters &drum)
  {
    double solid_volume = 0;
    if (sample.size_distribution == SizeDistribution::discrete)
      {
        const SizeClasses classes = discrete_size_classes(sample);
        for (std::size_t k = 0; k < classes.diameter.size(); ++k)
          solid_volume += classes.count[k] * M_PI / 6 * std::pow(classes.diameter[k], 3);
      }
    else
      {
        const double d_min = sample.minimum_diameter;
        const double d_max = sample.size_ratio * d_min;
        const double mean_cube = d_max > d_min
                                     ? 2 * d_max * d_max * d_min * d_min * (d_max - d_min) /
                                           (d_max * d_max - d_min * d_min)
                                     : std::pow(d_min, 3);
        solid_volume = sample.n_particles * M_PI / 6 * mean_cube;
      }
    const double drum_volume = solid_volume / bulk_solid_fraction / sample.filling_degree;

    DrumGeometry geometry;
    if (drum.diameter > 0)
      geometry.diameter = drum.diameter;
    else if (drum.length > 0)
      geometry.diameter = std::sqrt(4 * drum_volume / (M_PI * drum.length));
    else
      geometry.diameter = std::cbrt(4 * drum_volume / (M_PI * drum.length_to_diameter_ratio));
    geometry.length =
        drum.length > 0 ? drum.length : drum.length_to_diameter_ratio * geometry.diameter;
    geometry.angular_velocity = std::sqrt(drum.froude_number * gravity / geometry.diameter);
    geometry.period = 2 * M_PI / geometry.angular_velocity;
    return geometry;
  }

  ParticleSet fill_drum(const SampleSizes &sizes, const DrumGeometry &geometry,
                        double shell_inner_radius, double density, std::mt19937_64 &random)
  {
    const SizeClasses &classes = sizes.classes;
    const double d_max = *std::max_element(classes.diameter.begin(), classes.diameter.end());
    const double cell = 1.02 * d_max;
    const double radius = 0.5 * geometry.diameter;
    const double half_length = 0.5 * geometry.length;

    // Cells over the drum's bounding box, from the bottom up.
    std::vector<Vector> cells;
    const long n_across = static_cast<long>(geometry.diameter / cell);
    const long n_along = static_cast<long>(geometry.length / cell);
    const double margin_x = 0.5 * (geometry.diameter - n_across * cell);
    const double margin_y = 0.5 * (geometry.length - n_along * cell);
    for (long k = 0; k < n_across; ++k)
      for (long i = 0; i < n_across; ++i)
        for (long j = 0; j < n_along; ++j)
          cells.emplace_back(-radius + margin_x + i * cell, -half_length + margin_y + j * cell,
                             -radius + margin_x + k * cell);

    // Particles of each class in random order.
    std::vector<std::int32_t> order;
    for (std::size_t k = 0; k < classes.count.size(); ++k)
      order.insert(order.end(), classes.count[k], static_cast<std::int32_t>(k));
    std::shuffle(order.begin(), order.end(), random);

    // A cell holds per_side^3 slots for one class; a slot is used if its
    // sphere lies inside the drum with a gap of 1 % of its diameter.
    struct OpenCell
    {
      Vector low;
      int per_side = 0;
      int next_slot = 0;
    };
    auto slots_per_side = [&](double d) {
      return std::max(1, static_cast<int>(cell / (1.01 * d)));
    };
    // Placement groups: a class of the discrete form; in the continuous form
    // all particles with the same number of slots per side, whatever their
    // class, so that the cells are as full as the discrete form's.
    const bool continuous = sizes.distribution == SizeDistribution::continuous;
    std::vector<OpenCell> open(continuous
                                   ? std::size_t(slots_per_side(classes.lower_edge.front())) + 1
                                   : classes.diameter.size());
    std::size_t next_cell = 0;
    auto next_position = [&](std::size_t group, int per_side, double d) -> Vector {
      OpenCell &slot = open[group];
      while (true)
        {
          if (slot.next_slot == slot.per_side * slot.per_side * slot.per_side)
            {
              if (next_cell == cells.size())
                throw base::InputError(
                    "the drum (diameter " + std::to_string(geometry.diameter) + " m, length " +
                    std::to_string(geometry.length) + " m) cannot hold the " +
                    std::to_string(order.size()) +
                    " particles on a grid of cells of 1.02 d_max: lower Sample/Filling degree (a "
                    "larger drum), set a larger Drum/Diameter or Drum/Length, or use fewer "
                    "particles");
              slot = {cells[next_cell++], per_side, 0};
            }
          const int n = slot.per_side;
          const int s = slot.next_slot++;
          const Vector x =
              slot.low + cell / n * Vector(s % n + 0.5, (s / n) % n + 0.5, s / (n * n) + 0.5);
          if (std::hypot(x.x(), x.z()) + 0.505 * d < shell_inner_radius &&
              std::abs(x.y()) + 0.505 * d < half_length)
            return x;
        }
    };

    ParticleSet particles;
    std::vector<std::size_t> next_of_class(classes.diameter.size(), 0);
    for (const std::int32_t k : order)
      {
        const double d = sizes.diameters[k][next_of_class[k]++];
        const int per_side = slots_per_side(continuous ? d : classes.diameter[k]);
        particles.add(
            next_position(continuous ? std::size_t(per_side) : std::size_t(k), per_side, d),
            0.5 * d, density, k);
      }
    return particles;
  }

  namespace
  {
    std::string format_length(double value)
    {
      return base::format_number(value) + " m";
    }

    /// The size class of diameter @p d, or -1 if it is none of @p sizes'.
    int size_class_of(double d, const SampleSizes &sizes)
    {
      const SizeClasses &classes = sizes.classes;
      const std::size_t n = classes.diameter.size();
      constexpr double tolerance = 1e-6;
      if (sizes.distribution == SizeDistribution::discrete || n == 1 ||
          classes.lower_edge == classes.diameter)
        {
          for (std::size_t k = 0; k < n; ++k)
            if (std::abs(d - classes.diameter[k]) <= tolerance * classes.diameter[k])
              return static_cast<int>(k);
          return -1;
        }
      const double d_min = classes.lower_edge.front(), d_max = classes.diameter.back();
      if (d < d_min * (1 - tolerance) || d > d_max * (1 + tolerance))
        return -1;
      // The bins of sample_sizes: equal width in d, the last one closed.
      const double width = (d_max - d_min) / n;
      return static_cast<int>(
          std::min<double>(n - 1, std::max(0.0, std::floor((d - d_min) / width))));
    }
  } // namespace

  ParticleSet start_state_particles(const std::filesystem::path &file, const SampleSizes &sizes,
                                    const Walls &walls, double periodic_length, double density,
                                    double overlap_tolerance)
  {
    LammpsData data = read_lammps_data(file);
    ParticleSet &particles = data.particles;
    const std::int64_t n_particles =
        std::accumulate(sizes.classes.count.begin(), sizes.classes.count.end(), std::int64_t(0));
    const std::string name = "Sample/Start state = " + file.string();
    if (static_cast<std::int64_t>(particles.size()) != n_particles)
      throw base::InputError(name + ": the file holds " + std::to_string(particles.size()) +
                             " particles, Sample/Number of particles is " +
                             std::to_string(n_particles) + ": set it to " +
                             std::to_string(particles.size()));
    const std::size_t n_classes = sizes.classes.diameter.size();
    std::string class_list;
    for (const double d : sizes.classes.diameter)
      class_list += (class_list.empty() ? "" : ", ") + format_length(d);
    const double shell_radius = wall_inner_radius(walls);
    const double half_length = 0.5 * periodic_length;
    for (std::size_t i = 0; i < particles.size(); ++i)
      {
        const std::string where = file.string() + ":" + std::to_string(data.line[i]) + ": atom " +
                                  std::to_string(data.id[i]) + ": ";
        const double d = 2 * particles.radius[i];
        const int size_class = size_class_of(d, sizes);
        if (particles.size_class[i] >= static_cast<std::int32_t>(n_classes))
          throw base::InputError(
              where + "atom type " + std::to_string(particles.size_class[i] + 1) +
              ", but the case has " + std::to_string(n_classes) + " size classes (types 1 to " +
              std::to_string(n_classes) + ", Sample/Number of size classes)");
        if (size_class < 0)
          throw base::InputError(where + "diameter " + format_length(d) +
                                 " is not among the case's size classes (" + class_list +
                                 ": Sample/Minimum diameter, Size ratio, Number of size classes, "
                                 "Size distribution)");
        if (sizes.distribution == SizeDistribution::discrete &&
            size_class != particles.size_class[i])
          throw base::InputError(
              where + "atom type " + std::to_string(particles.size_class[i] + 1) +
              " with the diameter " + format_length(d) + " of size class " +
              std::to_string(size_class + 1) + " (type k is the k-th class, from the smallest)");
        particles.size_class[i] = size_class;
        if (std::abs(data.density[i] - density) > 1e-6 * density)
          throw base::InputError(where + "density " + std::to_string(data.density[i]) +
                                 " kg/m^3, but DEM/Density = " + std::to_string(density) +
                                 " kg/m^3");
        const Vector &x = particles.position[i];
        const double reach = std::hypot(x.x(), x.z()) + particles.radius[i] - shell_radius;
        const double axial_reach = periodic_length > 0 ? std::abs(x.y()) - half_length
                                                       : std::abs(x.y()) + particles.radius[i] -
                                                             walls.containment_half_length;
        if (reach > overlap_tolerance || axial_reach > overlap_tolerance)
          throw base::InputError(
              where + "the sphere at (" + std::to_string(x.x()) + ", " + std::to_string(x.y()) +
              ", " + std::to_string(x.z()) + ") m reaches " +
              format_length(std::max(reach, axial_reach)) + " beyond the case's drum (shell at " +
              format_length(shell_radius) + " from the axis, " +
              (periodic_length > 0
                   ? "period " + format_length(periodic_length)
                   : "lateral walls at y = -+" + format_length(walls.containment_half_length)) +
              "; Drum/Diameter, Drum/Length, DEM/Wall mesh file)");
      }
    sort_spatially(data);
    // Masses and inertias from the case's density, to the last bit.
    ParticleSet start;
    for (std::size_t i = 0; i < particles.size(); ++i)
      {
        start.add(particles.position[i], particles.radius[i], density, particles.size_class[i]);
        start.velocity.back() = particles.velocity[i];
        start.angular_velocity.back() = particles.angular_velocity[i];
      }
    return start;
  }

  Walls drum_walls(DrumGeometry &geometry, const SimulationParameters &simulation)
  {
    Walls walls;
    const double radius = 0.5 * geometry.diameter;
    const double half_length = 0.5 * geometry.length;
    if (simulation.wall_model == WallModel::mesh && !simulation.wall_mesh_file.empty())
      {
        // The file's drum as it is, end caps included.
        walls.mesh = TriangleMesh::read_stl(simulation.wall_mesh_file);
        walls.mesh->face_the_axis();
        double file_radius = 0, file_half_length = 0;
        for (const Vector &v : walls.mesh->vertex_positions())
          {
            file_radius = std::max(file_radius, std::hypot(v.x(), v.z()));
            file_half_length = std::max(file_half_length, std::abs(v.y()));
          }
        walls.containment_radius = file_radius;
        walls.containment_half_length = file_half_length;
        const double froude_number =
            geometry.angular_velocity * geometry.angular_velocity * geometry.diameter / gravity;
        geometry.diameter = 2 * file_radius;
        geometry.length = 2 * file_half_length;
        geometry.angular_velocity = std::sqrt(froude_number * gravity / geometry.diameter);
        geometry.period = 2 * M_PI / geometry.angular_velocity;
        return walls;
      }
    const bool periodic = simulation.axial_boundary == AxialBoundary::periodic;
    // A periodic bed's particles pass the ends by up to half the skin
    // between two wraps: its shell reaches half a length beyond them.
    if (simulation.wall_model == WallModel::mesh)
      {
        walls.mesh = TriangleMesh::drum(radius, (periodic ? 2 : 1) * geometry.length,
                                        static_cast<int>(simulation.wall_mesh_segments), false);
        walls.mesh->face_the_axis();
      }
    else
      walls.cylinder = CylinderWall{radius};
    walls.containment_radius = radius;
    if (periodic)
      return walls;
    walls.planes.push_back({Vector(0, -half_length, 0), Vector(0, 1, 0)});
    walls.planes.push_back({Vector(0, half_length, 0), Vector(0, -1, 0)});
    walls.containment_half_length = half_length;
    return walls;
  }

  double wall_inner_radius(const Walls &walls)
  {
    if (walls.cylinder)
      return walls.cylinder->radius;
    double inner = INFINITY;
    const auto &vertices = walls.mesh->vertex_positions();
    for (const auto &t : walls.mesh->triangle_vertices())
      {
        const Vector normal =
            (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]).normalized();
        if (std::abs(normal.y()) < 0.5) // a shell facet, not an end cap
          inner = std::min(inner, std::abs(normal.dot(vertices[t[0]])));
      }
    return inner;
  }
} // namespace dem
