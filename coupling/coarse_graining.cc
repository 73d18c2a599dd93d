#include <coupling/coarse_graining.h>

#include <base/hdf5_file.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace coupling
{
  double ParticleSnapshot::volume(std::size_t i) const
  {
    return 4 * M_PI / 3 * radius[i] * radius[i] * radius[i];
  }

  double ParticleSnapshot::mean_diameter() const
  {
    double volume_sum = 0, weighted = 0;
    for (std::size_t i = 0; i < radius.size(); ++i)
      {
        volume_sum += volume(i);
        weighted += volume(i) * 2 * radius[i];
      }
    return volume_sum > 0 ? weighted / volume_sum : 0;
  }

  ParticleSnapshot read_particle_snapshot(const std::filesystem::path &file, double density,
                                          int n_classes)
  {
    const base::Hdf5Reader reader(file);
    auto vectors = [&](const std::string &name) {
      const auto data = reader.read<double>(name);
      if (data.shape.size() != 2 || data.shape[1] != 3)
        throw std::runtime_error(file.string() + ": " + name + " is not an n x 3 array");
      std::vector<Eigen::Vector3d> result(data.shape[0]);
      for (std::size_t i = 0; i < result.size(); ++i)
        result[i] = Eigen::Vector3d(&data.values[3 * i]);
      return result;
    };
    ParticleSnapshot snapshot;
    snapshot.position = vectors("particles/position");
    snapshot.velocity = vectors("particles/velocity");
    snapshot.radius = reader.read<double>("particles/radius").values;
    const auto classes = reader.read<std::int64_t>("particles/size_class").values;
    snapshot.size_class.assign(classes.begin(), classes.end());
    snapshot.n_classes = n_classes;
    for (const int k : snapshot.size_class)
      if (k < 0 || k >= n_classes)
        throw std::runtime_error(file.string() + ": size class " + std::to_string(k) +
                                 " outside 0.." + std::to_string(n_classes - 1));
    if (snapshot.velocity.size() != snapshot.position.size() ||
        snapshot.radius.size() != snapshot.position.size() ||
        snapshot.size_class.size() != snapshot.position.size())
      throw std::runtime_error(file.string() + ": the particle arrays differ in length");
    for (const double r : snapshot.radius)
      snapshot.mass.push_back(density * 4 * M_PI / 3 * r * r * r);

    const auto first = reader.read<std::int64_t>("contacts/first").values;
    const auto second = reader.read<std::int64_t>("contacts/second").values;
    const auto point = vectors("contacts/point");
    const auto force = vectors("contacts/force");
    // Snapshots from before the periodic axis, and LAMMPS dumps, have no branches.
    const bool with_branch = reader.exists("contacts/branch");
    const auto branch = with_branch ? vectors("contacts/branch") : point;
    if (second.size() != first.size() || point.size() != first.size() ||
        force.size() != first.size() || branch.size() != first.size())
      throw std::runtime_error(file.string() + ": the contact arrays differ in length");
    for (std::size_t c = 0; c < first.size(); ++c)
      snapshot.contacts.push_back({first[c], second[c], point[c], force[c],
                                   with_branch ? std::optional(branch[c]) : std::nullopt});
    snapshot.time = reader.read_attribute<double>("/", "time_s");
    snapshot.rotations = reader.read_attribute<double>("/", "rotations");
    return snapshot;
  }

  ParticleSnapshot snapshot_of(const dem::Simulation &simulation, int n_classes, double rotations)
  {
    const dem::ParticleSet &particles = simulation.particles();
    ParticleSnapshot snapshot;
    snapshot.position = particles.position;
    snapshot.velocity = particles.velocity;
    snapshot.radius = particles.radius;
    snapshot.mass = particles.mass;
    snapshot.size_class.assign(particles.size_class.begin(), particles.size_class.end());
    snapshot.n_classes = n_classes;
    for (const auto &contact : simulation.contacts())
      snapshot.contacts.push_back(
          {contact.i, contact.j, contact.point, contact.force, contact.branch});
    snapshot.time = simulation.time();
    snapshot.rotations = rotations;
    return snapshot;
  }

  std::size_t Grid::n_nodes() const
  {
    return std::accumulate(n.begin(), n.end(), std::size_t(1), std::multiplies<>());
  }

  double CoarseGrainedFields::concentration(std::size_t node, int k) const
  {
    const double total = volume_fraction[node];
    return total > 0 ? class_volume_fraction[node * n_classes + k] / total : 0;
  }

  double CoarseGrainedFields::class_velocity(std::size_t node, int k, int a) const
  {
    const double nu_k = class_volume_fraction[node * n_classes + k];
    return nu_k > 0 ? class_volume_flux[3 * (node * n_classes + k) + a] / nu_k : 0;
  }

  double CoarseGrainedFields::volume_averaged_velocity(std::size_t node, int a) const
  {
    double flux = 0;
    for (int k = 0; k < n_classes; ++k)
      flux += class_volume_flux[3 * (node * n_classes + k) + a];
    return volume_fraction[node] > 0 ? flux / volume_fraction[node] : 0;
  }

  namespace
  {
    /// The per-node sums of the particle fields, in this order.
    struct Layout
    {
      int n_classes, dim;
      int classes() const { return 0; }                          // sum V_i phi, per class
      int mass() const { return n_classes; }                     // sum m phi
      int momentum() const { return mass() + 1; }                // sum m v phi
      int flux() const { return momentum() + 3; }                // sum m v_a v_b phi, a <= b
      int first_moment() const { return flux() + 6; }            // sum m phi dx
      int second_moment() const { return first_moment() + dim; } // sum m phi dx dx
      int velocity_moment() const { return second_moment() + dim * dim; } // sum m phi v_a dx_b
      int class_flux() const { return velocity_moment() + 3 * dim; } // sum V_i v_i phi, per class
      int stride() const { return class_flux() + 3 * n_classes; }
    };

    /// Maps lab positions to the grid's coordinates, and each grid direction
    /// to its direction in the lab.
    template <int dim>
    struct Mapping
    {
      using Point = Eigen::Matrix<double, dim, 1>;
      Coordinates coordinates;
      CoarseGrainingSettings settings;

      Point operator()(const Eigen::Vector3d &x) const
      {
        Point p;
        if constexpr (dim == 3)
          p = x;
        else if constexpr (dim == 2)
          p << x.x(), x.z();
        else if (coordinates == Coordinates::along_y)
          p << x.y();
        else
          p << (x.x() - settings.line_origin[0]) * settings.line_direction[0] +
                   (x.z() - settings.line_origin[1]) * settings.line_direction[1];
        return p;
      }

      Eigen::Vector3d direction(int b) const
      {
        if constexpr (dim == 3)
          return Eigen::Vector3d::Unit(b);
        else if constexpr (dim == 2)
          return Eigen::Vector3d::Unit(b == 0 ? 0 : 2);
        else if (coordinates == Coordinates::along_y)
          return Eigen::Vector3d::UnitY();
        else
          return {settings.line_direction[0], 0, settings.line_direction[1]};
      }

      /// Whether a point at @p x takes part (the slab of the cross-section).
      bool counts(const Eigen::Vector3d &x) const
      {
        return coordinates != Coordinates::cross_section ||
               std::abs(x.y() - settings.slab_centre) < settings.slab_half_length;
      }
    };

    /// Calls visit(node, distance vector node - X) for every node within
    /// the box [low - c, high + c] of the grid row with first index @p row.
    template <int dim, typename Visit>
    void for_nodes_near(const Grid &grid, std::size_t row, const Eigen::Matrix<double, dim, 1> &low,
                        const Eigen::Matrix<double, dim, 1> &high, double c, Visit &&visit)
    {
      std::array<long, dim> first{}, last{};
      first[0] = last[0] = static_cast<long>(row);
      for (int a = 1; a < dim; ++a)
        {
          first[a] = std::max(
              0L, static_cast<long>(std::ceil((low[a] - c - grid.origin[a]) / grid.spacing)));
          last[a] = std::min(
              static_cast<long>(grid.n[a]) - 1,
              static_cast<long>(std::floor((high[a] + c - grid.origin[a]) / grid.spacing)));
          if (last[a] < first[a])
            return;
        }
      Eigen::Matrix<double, dim, 1> node;
      node[0] = grid.origin[0] + row * grid.spacing;
      if constexpr (dim == 1)
        visit(row, node);
      else if constexpr (dim == 2)
        for (long j = first[1]; j <= last[1]; ++j)
          {
            node[1] = grid.origin[1] + j * grid.spacing;
            visit(row * grid.n[1] + j, node);
          }
      else
        for (long j = first[1]; j <= last[1]; ++j)
          for (long k = first[2]; k <= last[2]; ++k)
            {
              node[1] = grid.origin[1] + j * grid.spacing;
              node[2] = grid.origin[2] + k * grid.spacing;
              visit((row * grid.n[1] + j) * grid.n[2] + k, node);
            }
    }

    /// Items (particles or contacts) sorted by their first grid coordinate,
    /// so that each row of nodes finds those within its reach by bisection.
    struct SortedAlongFirst
    {
      std::vector<std::size_t> order;
      std::vector<double> key;

      explicit SortedAlongFirst(const std::vector<double> &first_coordinate)
      {
        order.resize(first_coordinate.size());
        std::iota(order.begin(), order.end(), 0);
        std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
          return first_coordinate[a] < first_coordinate[b];
        });
        for (const std::size_t i : order)
          key.push_back(first_coordinate[i]);
      }

      /// The positions in order of the items with key in (low, high).
      std::pair<std::size_t, std::size_t> between(double low, double high) const
      {
        return {
            static_cast<std::size_t>(std::upper_bound(key.begin(), key.end(), low) - key.begin()),
            static_cast<std::size_t>(std::lower_bound(key.begin(), key.end(), high) - key.begin())};
      }
    };

    /// 1 over the measure that turns a node's sums into densities: the
    /// slab's length for the cross-section, the slice's bulk volume per unit
    /// length (its solid volume per length @p solid over the reference
    /// fraction) for the 1-D profiles, 1 in 3-D; 0 where a profile is empty.
    double per_measure(const Grid &grid, const CoarseGrainingSettings &settings, double solid)
    {
      if (grid.coordinates == Coordinates::cross_section)
        return 1 / (2 * settings.slab_half_length);
      if (grid.dimension() == 1)
        return solid > 0 ? settings.reference_solid_fraction / solid : 0;
      return 1;
    }

    /// du_a/dx_b in grid coordinates from the kernel-weighted least-squares
    /// fit v_i = u_0 + g (X_i - x): the normal equations
    /// [W, S1^T; S1, S2] [u_0; g_a] = [sum w v_a; sum w v_a dx], w = m phi.
    /// Zero where the particles do not span the grid's dimensions.
    template <int dim>
    Eigen::Matrix<double, 3, dim> fitted_gradient(const double *sums, const Layout &layout,
                                                  double width)
    {
      using Matrix = Eigen::Matrix<double, dim + 1, dim + 1>;
      Matrix normal;
      normal(0, 0) = sums[layout.mass()];
      for (int a = 0; a < dim; ++a)
        {
          normal(0, a + 1) = normal(a + 1, 0) = sums[layout.first_moment() + a] / width;
          for (int b = 0; b < dim; ++b)
            normal(a + 1, b + 1) = sums[layout.second_moment() + a * dim + b] / (width * width);
        }
      Eigen::Matrix<double, 3, dim> gradient = Eigen::Matrix<double, 3, dim>::Zero();
      if (!(normal(0, 0) > 0))
        return gradient;
      // The pivots of the LDL^T factors: a tiny one means the particles lie
      // (nearly) on a plane or a line through the node's support.
      const Eigen::LDLT<Matrix> solver(normal);
      const auto pivots = solver.vectorD().cwiseAbs();
      if (!(pivots.minCoeff() > 1e-8 * pivots.maxCoeff()))
        return gradient;
      for (int c = 0; c < 3; ++c)
        {
          Eigen::Matrix<double, dim + 1, 1> rhs;
          rhs[0] = sums[layout.momentum() + c];
          for (int b = 0; b < dim; ++b)
            rhs[b + 1] = sums[layout.velocity_moment() + c * dim + b] / width;
          const Eigen::Matrix<double, dim + 1, 1> solution = solver.solve(rhs);
          for (int b = 0; b < dim; ++b)
            gradient(c, b) = solution[b + 1] / width;
        }
      return gradient;
    }

    template <int dim>
    CoarseGrainedFields particle_fields(const ParticleSnapshot &snapshot, const Grid &grid,
                                        const CoarseGrainingSettings &settings)
    {
      using Point = Eigen::Matrix<double, dim, 1>;
      const Mapping<dim> map{grid.coordinates, settings};
      const Kernel<dim> kernel(settings.kernel, settings.width);
      const double c = kernel.cutoff();
      const Layout layout{snapshot.n_classes, dim};
      const int stride = layout.stride();

      std::vector<std::size_t> taking_part;
      std::vector<Point> at;
      std::vector<double> first;
      for (std::size_t i = 0; i < snapshot.position.size(); ++i)
        if (map.counts(snapshot.position[i]))
          {
            taking_part.push_back(i);
            at.push_back(map(snapshot.position[i]));
            first.push_back(at.back()[0]);
          }
      const SortedAlongFirst sorted(first);

      std::vector<double> sums(grid.n_nodes() * stride, 0.0);
#pragma omp parallel for schedule(dynamic)
      for (std::size_t row = 0; row < grid.n[0]; ++row)
        {
          const double x_row = grid.origin[0] + row * grid.spacing;
          const auto [begin, end] = sorted.between(x_row - c, x_row + c);
          for (std::size_t s = begin; s < end; ++s)
            {
              const std::size_t p = sorted.order[s];
              const std::size_t i = taking_part[p];
              const Point &X = at[p];
              const double m = snapshot.mass[i];
              const Eigen::Vector3d &v = snapshot.velocity[i];
              const double volume = snapshot.volume(i);
              for_nodes_near<dim>(grid, row, X, X, c, [&](std::size_t node, const Point &x) {
                const Point dx = X - x;
                const double distance_squared = dx.squaredNorm();
                if (distance_squared >= c * c)
                  return;
                const double phi = kernel(std::sqrt(distance_squared));
                double *sum = &sums[node * stride];
                const double w = m * phi;
                sum[layout.classes() + snapshot.size_class[i]] += volume * phi;
                for (int a = 0; a < 3; ++a)
                  sum[layout.class_flux() + 3 * snapshot.size_class[i] + a] += volume * phi * v[a];
                sum[layout.mass()] += w;
                for (int a = 0, ab = 0; a < 3; ++a)
                  {
                    sum[layout.momentum() + a] += w * v[a];
                    for (int b = a; b < 3; ++b, ++ab)
                      sum[layout.flux() + ab] += w * v[a] * v[b];
                  }
                for (int a = 0; a < dim; ++a)
                  {
                    sum[layout.first_moment() + a] += w * dx[a];
                    for (int b = 0; b < dim; ++b)
                      sum[layout.second_moment() + a * dim + b] += w * dx[a] * dx[b];
                  }
                for (int a = 0; a < 3; ++a)
                  for (int b = 0; b < dim; ++b)
                    sum[layout.velocity_moment() + a * dim + b] += w * v[a] * dx[b];
              });
            }
        }

      CoarseGrainedFields fields;
      fields.grid = grid;
      fields.n_classes = snapshot.n_classes;
      const std::size_t n = grid.n_nodes();
      fields.volume_fraction.assign(n, 0);
      fields.class_volume_fraction.assign(n * snapshot.n_classes, 0);
      fields.class_volume_flux.assign(3 * n * snapshot.n_classes, 0);
      fields.density.assign(n, 0);
      fields.momentum.assign(3 * n, 0);
      fields.velocity.assign(3 * n, 0);
      fields.kinetic_stress.assign(9 * n, 0);
      fields.contact_stress.assign(9 * n, 0);
      fields.velocity_gradient.assign(9 * n, 0);
      const bool profile = dim == 1;
      for (std::size_t node = 0; node < n; ++node)
        {
          const double *sum = &sums[node * stride];
          double solid = 0;
          for (int k = 0; k < snapshot.n_classes; ++k)
            solid += sum[layout.classes() + k];
          const double per = per_measure(grid, settings, solid);
          for (int k = 0; k < snapshot.n_classes; ++k)
            {
              const double nu_k = sum[layout.classes() + k] * (profile ? 1 : per);
              fields.class_volume_fraction[node * snapshot.n_classes + k] = nu_k;
              fields.volume_fraction[node] += nu_k;
              for (int a = 0; a < 3; ++a)
                fields.class_volume_flux[3 * (node * snapshot.n_classes + k) + a] =
                    sum[layout.class_flux() + 3 * k + a] * (profile ? 1 : per);
            }
          const double rho = sum[layout.mass()] * per;
          fields.density[node] = rho;
          if (!(rho > 0))
            continue;
          Eigen::Vector3d u;
          for (int a = 0; a < 3; ++a)
            {
              fields.momentum[3 * node + a] = sum[layout.momentum() + a] * per;
              u[a] = sum[layout.momentum() + a] / sum[layout.mass()];
              fields.velocity[3 * node + a] = u[a];
            }
          for (int a = 0, ab = 0; a < 3; ++a)
            for (int b = a; b < 3; ++b, ++ab)
              {
                const double k_ab = sum[layout.flux() + ab] * per - rho * u[a] * u[b];
                fields.kinetic_stress[9 * node + 3 * a + b] = k_ab;
                fields.kinetic_stress[9 * node + 3 * b + a] = k_ab;
              }
          const Eigen::Matrix<double, 3, dim> g = fitted_gradient<dim>(sum, layout, settings.width);
          Eigen::Matrix3d gradient = Eigen::Matrix3d::Zero();
          for (int b = 0; b < dim; ++b)
            gradient += g.col(b) * map.direction(b).transpose();
          Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
              &fields.velocity_gradient[9 * node]) = gradient;
        }
      return fields;
    }

    template <int dim>
    void contact_stress(const ParticleSnapshot &snapshot, const CoarseGrainingSettings &settings,
                        CoarseGrainedFields &fields)
    {
      using Point = Eigen::Matrix<double, dim, 1>;
      const Grid &grid = fields.grid;
      const Mapping<dim> map{grid.coordinates, settings};
      const Kernel<dim> kernel(settings.kernel, settings.width);
      const double c = kernel.cutoff();

      // The branch of each contact, from the other particle's centre (or the
      // wall's contact point) to the centre of the particle the force acts on.
      struct Branch
      {
        Point from, to, low, high;
        Eigen::Matrix3d moment; // l (x) f
      };
      std::vector<Branch> branches;
      std::vector<double> middle;
      double longest = 0;
      for (const auto &contact : snapshot.contacts)
        {
          if (!map.counts(contact.point))
            continue;
          const Eigen::Vector3d &to = snapshot.position[contact.i];
          const Eigen::Vector3d from = contact.branch ? Eigen::Vector3d(to - *contact.branch)
                                       : contact.j < 0 ? contact.point
                                                       : snapshot.position[contact.j];
          Branch branch{map(from), map(to), {}, {}, (to - from) * contact.force.transpose()};
          branch.low = branch.from.cwiseMin(branch.to);
          branch.high = branch.from.cwiseMax(branch.to);
          longest = std::max(longest, branch.high[0] - branch.low[0]);
          middle.push_back(0.5 * (branch.low[0] + branch.high[0]));
          branches.push_back(std::move(branch));
        }
      const SortedAlongFirst sorted(middle);

      const std::size_t n = grid.n_nodes();
      std::vector<double> sums(9 * n, 0.0);
#pragma omp parallel for schedule(dynamic)
      for (std::size_t row = 0; row < grid.n[0]; ++row)
        {
          const double x_row = grid.origin[0] + row * grid.spacing;
          const auto [begin, end] =
              sorted.between(x_row - c - longest / 2, x_row + c + longest / 2);
          for (std::size_t s = begin; s < end; ++s)
            {
              const Branch &branch = branches[sorted.order[s]];
              if (branch.low[0] - c >= x_row || branch.high[0] + c <= x_row)
                continue;
              const Point l = branch.to - branch.from;
              for_nodes_near<dim>(grid, row, branch.low, branch.high, c,
                                  [&](std::size_t node, const Point &x) {
                                    const double psi = kernel.line_integral(x, branch.to, l);
                                    if (psi == 0)
                                      return;
                                    for (int ab = 0; ab < 9; ++ab)
                                      sums[9 * node + ab] += psi * branch.moment(ab / 3, ab % 3);
                                  });
            }
        }

      // The same measure as the particle fields' (the 1-D profiles' volume
      // fractions hold the solid volume per unit length).
      for (std::size_t node = 0; node < n; ++node)
        {
          const double per = per_measure(grid, settings, fields.volume_fraction[node]);
          for (int ab = 0; ab < 9; ++ab)
            fields.contact_stress[9 * node + ab] = sums[9 * node + ab] * per;
        }
    }

    /// Shear rate, pressure and granular temperature from the other fields.
    void derive_scalars(CoarseGrainedFields &fields)
    {
      const std::size_t n = fields.grid.n_nodes();
      fields.shear_rate.assign(n, 0);
      fields.pressure.assign(n, 0);
      fields.granular_temperature.assign(n, 0);
      for (std::size_t node = 0; node < n; ++node)
        {
          using RowMajor = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
          const Eigen::Map<const RowMajor> gradient(&fields.velocity_gradient[9 * node]);
          const Eigen::Map<const RowMajor> kinetic(&fields.kinetic_stress[9 * node]);
          const Eigen::Map<const RowMajor> contact(&fields.contact_stress[9 * node]);
          const Eigen::Matrix3d strain_rate = 0.5 * (gradient + gradient.transpose());
          fields.shear_rate[node] = std::sqrt(2 * strain_rate.squaredNorm());
          fields.pressure[node] = (kinetic.trace() + contact.trace()) / 3;
          const double rho = fields.density[node];
          fields.granular_temperature[node] = rho > 0 ? kinetic.trace() / (3 * rho) : 0;
        }
    }

    void check(const Grid &grid, const CoarseGrainingSettings &settings)
    {
      const int expected = grid.coordinates == Coordinates::volume          ? 3
                           : grid.coordinates == Coordinates::cross_section ? 2
                                                                            : 1;
      if (grid.dimension() != expected || static_cast<int>(grid.origin.size()) != expected)
        throw std::invalid_argument("coarse_grain: the grid's dimension does not match its "
                                    "coordinates");
      if (!(grid.spacing > 0) || !(settings.width > 0))
        throw std::invalid_argument("coarse_grain: spacing and width must be positive");
      if (grid.coordinates == Coordinates::cross_section && !(settings.slab_half_length > 0))
        throw std::invalid_argument("coarse_grain: the cross-section needs a slab length");
    }
  } // namespace

  CoarseGrainedFields coarse_grain(const ParticleSnapshot &snapshot, const Grid &grid,
                                   const CoarseGrainingSettings &settings, bool with_contact_stress)
  {
    check(grid, settings);
    CoarseGrainedFields fields;
    switch (grid.dimension())
      {
      case 1:
        fields = particle_fields<1>(snapshot, grid, settings);
        break;
      case 2:
        fields = particle_fields<2>(snapshot, grid, settings);
        break;
      default:
        fields = particle_fields<3>(snapshot, grid, settings);
      }
    if (with_contact_stress)
      add_contact_stress(snapshot, settings, fields);
    else
      derive_scalars(fields);
    return fields;
  }

  void add_contact_stress(const ParticleSnapshot &snapshot, const CoarseGrainingSettings &settings,
                          CoarseGrainedFields &fields)
  {
    check(fields.grid, settings);
    switch (fields.grid.dimension())
      {
      case 1:
        contact_stress<1>(snapshot, settings, fields);
        break;
      case 2:
        contact_stress<2>(snapshot, settings, fields);
        break;
      default:
        contact_stress<3>(snapshot, settings, fields);
      }
    derive_scalars(fields);
  }

  void TimeAverage::add(const CoarseGrainedFields &fields)
  {
    const std::size_t n = fields.grid.n_nodes();
    if (count == 0)
      {
        sum = fields;
        momentum_flux.assign(9 * n, 0.0);
        weighted_gradient.assign(9 * n, 0.0);
      }
    else
      {
        if (fields.grid.n != sum.grid.n)
          throw std::invalid_argument("TimeAverage: the fields lie on different grids");
        auto accumulate = [&](std::vector<double> CoarseGrainedFields::*member) {
          for (std::size_t a = 0; a < (sum.*member).size(); ++a)
            (sum.*member)[a] += (fields.*member)[a];
        };
        accumulate(&CoarseGrainedFields::volume_fraction);
        accumulate(&CoarseGrainedFields::class_volume_fraction);
        accumulate(&CoarseGrainedFields::class_volume_flux);
        accumulate(&CoarseGrainedFields::density);
        accumulate(&CoarseGrainedFields::momentum);
        accumulate(&CoarseGrainedFields::contact_stress);
      }
    for (std::size_t node = 0; node < n; ++node)
      for (int ab = 0; ab < 9; ++ab)
        {
          momentum_flux[9 * node + ab] +=
              fields.kinetic_stress[9 * node + ab] + fields.density[node] *
                                                         fields.velocity[3 * node + ab / 3] *
                                                         fields.velocity[3 * node + ab % 3];
          weighted_gradient[9 * node + ab] +=
              fields.density[node] * fields.velocity_gradient[9 * node + ab];
        }
    ++count;
  }

  CoarseGrainedFields TimeAverage::result() const
  {
    if (count == 0)
      throw std::logic_error("TimeAverage: no fields added");
    CoarseGrainedFields mean = sum;
    const double share = 1.0 / count;
    for (auto member :
         {&CoarseGrainedFields::volume_fraction, &CoarseGrainedFields::class_volume_fraction,
          &CoarseGrainedFields::class_volume_flux, &CoarseGrainedFields::density,
          &CoarseGrainedFields::momentum, &CoarseGrainedFields::contact_stress})
      for (double &value : mean.*member)
        value *= share;
    const std::size_t n = mean.grid.n_nodes();
    for (std::size_t node = 0; node < n; ++node)
      {
        const double rho = mean.density[node];
        for (int a = 0; a < 3; ++a)
          mean.velocity[3 * node + a] = rho > 0 ? mean.momentum[3 * node + a] / rho : 0;
        for (int ab = 0; ab < 9; ++ab)
          {
            mean.kinetic_stress[9 * node + ab] =
                rho > 0
                    ? share * momentum_flux[9 * node + ab] -
                          rho * mean.velocity[3 * node + ab / 3] * mean.velocity[3 * node + ab % 3]
                    : 0;
            mean.velocity_gradient[9 * node + ab] =
                rho > 0 ? share * weighted_gradient[9 * node + ab] / rho : 0;
          }
      }
    derive_scalars(mean);
    return mean;
  }
} // namespace coupling
