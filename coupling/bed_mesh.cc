#include <coupling/bed_mesh.h>

#include <base/atomic_file.h>

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/grid/manifold_lib.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/matrix_tools.h>
#include <deal.II/numerics/vector_tools.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace coupling
{
  double BedRegion::slope_angle() const
  {
    return std::atan2(normal[0], normal[1]) * 180 / M_PI;
  }

  double BedRegion::area() const
  {
    const double d = std::clamp(offset, -radius, radius);
    return radius * radius * std::acos(-d / radius) + d * std::sqrt(radius * radius - d * d);
  }

  BedRegion find_bed_region(const CoarseGrainedFields &cross_section, double drum_radius,
                            double surface_share)
  {
    const Grid &grid = cross_section.grid;
    if (grid.coordinates != Coordinates::cross_section)
      throw std::invalid_argument("find_bed_region needs the cross-section's fields");
    const std::size_t nx = grid.n[0], nz = grid.n[1];
    const double h = grid.spacing;
    auto x_of = [&](std::size_t i) { return grid.origin[0] + i * h; };
    auto z_of = [&](std::size_t k) { return grid.origin[1] + k * h; };
    auto nu = [&](std::size_t i, std::size_t k) {
      return cross_section.volume_fraction[i * nz + k];
    };

    std::vector<double> inside;
    for (std::size_t i = 0; i < nx; ++i)
      for (std::size_t k = 0; k < nz; ++k)
        if (nu(i, k) > 0 && std::hypot(x_of(i), z_of(k)) < drum_radius)
          inside.push_back(nu(i, k));
    if (inside.empty())
      throw std::runtime_error("find_bed_region: the cross-section holds no particles");
    std::sort(inside.begin(), inside.end());
    const double half = 0.5 * inside[static_cast<std::size_t>(0.95 * (inside.size() - 1))];

    // Each column's surface: where nu falls through half the bulk value on
    // the way up, between the last node above it and the first below.
    std::vector<std::pair<double, double>> surface;
    for (std::size_t i = 0; i < nx; ++i)
      for (std::size_t k = nz - 1; k-- > 0;)
        if (nu(i, k) >= half)
          {
            const double above = nu(i, k + 1);
            surface.emplace_back(x_of(i), z_of(k) + h * (nu(i, k) - half) / (nu(i, k) - above));
            break;
          }
    const double low = surface.front().first, high = surface.back().first;
    const double middle = 0.5 * (low + high), reach = 0.5 * surface_share * (high - low);
    double n = 0, sx = 0, sz = 0, sxx = 0, sxz = 0;
    for (const auto &[x, z] : surface)
      if (std::abs(x - middle) <= reach)
        {
          ++n;
          sx += x;
          sz += z;
          sxx += x * x;
          sxz += x * z;
        }
    if (n < 2)
      throw std::runtime_error("find_bed_region: too few columns to fit the free surface");
    const double slope = (n * sxz - sx * sz) / (n * sxx - sx * sx);
    const double intercept = (sz - slope * sx) / n;
    const double norm = std::hypot(1.0, slope);
    BedRegion bed;
    bed.radius = drum_radius;
    bed.normal = dealii::Point<2>(-slope / norm, 1 / norm);
    bed.offset = intercept / norm;
    if (!(std::abs(bed.offset) < drum_radius))
      throw std::runtime_error("find_bed_region: the fitted free surface misses the drum");
    return bed;
  }

  void make_bed_mesh(const BedRegion &bed, unsigned int refinements, dealii::Triangulation<2> &mesh)
  {
    const double R = bed.radius, d = bed.offset;
    dealii::GridGenerator::half_hyper_ball(mesh, dealii::Point<2>(), R);
    mesh.refine_global(refinements);

    // The half disk x >= 0 in coordinates (s, t): t = y / R along its flat
    // side, s = x / sqrt(R^2 - y^2) from the flat side (0) to the arc (1).
    // On the segment, t runs along the surface, u = t a with a the chord's
    // half-length, and s from the surface down to the drum wall:
    //   p = d n + u tau - s (d + sqrt(R^2 - u^2)) n,  tau = (n_z, -n_x),
    // which keeps the orientation of the cells (det[-n, tau] = 1) and puts
    // the arc s = 1 on the drum's circle |p| = R.
    const dealii::Tensor<1, 2> n = bed.normal;
    const dealii::Tensor<1, 2> tau({n[1], -n[0]});
    const double a = std::sqrt(R * R - d * d);
    dealii::GridTools::transform(
        [&](const dealii::Point<2> &p) {
          const double across = std::sqrt(std::max(0.0, R * R - p[1] * p[1]));
          const double s = across > 1e-12 * R ? std::min(1.0, p[0] / across) : 0.0;
          const double u = p[1] / R * a;
          return dealii::Point<2>(d * n + u * tau - s * (d + std::sqrt(R * R - u * u)) * n);
        },
        mesh);
    // The arc lies on the drum's circle about the axis: the same manifold.
    mesh.set_manifold(0, dealii::SphericalManifold<2>(dealii::Point<2>()));
  }

  unsigned int axial_layers_of(const BedRegion &bed, unsigned int refinements, double half_length,
                               unsigned int axial_layers)
  {
    if (axial_layers > 0)
      return axial_layers;
    const double cell_width = bed.radius / std::pow(2.0, refinements + 1);
    return std::max(1U, static_cast<unsigned int>(std::lround(2 * half_length / cell_width)));
  }

  void make_bed_mesh(const BedRegion &bed, unsigned int refinements, double half_length,
                     unsigned int axial_layers, dealii::Triangulation<3> &mesh)
  {
    dealii::Triangulation<2> section, coarse;
    make_bed_mesh(bed, refinements, section);
    dealii::GridGenerator::flatten_triangulation(section, coarse);
    const unsigned int layers = axial_layers_of(bed, refinements, half_length, axial_layers);
    // deal.II extrudes along its z from 0 to 2L, with n_slices planes of
    // vertices; the map (X, Y, Z) -> (X, L - Z, Y) turns that into the lab's
    // y from L to -L, with the cross-section's (X, Y) the lab's (x, z), and
    // keeps the orientation of the cells (its determinant is 1).
    dealii::GridGenerator::extrude_triangulation(coarse, layers + 1, 2 * half_length, mesh);
    dealii::GridTools::transform(
        [half_length](const dealii::Point<3> &p) {
          return dealii::Point<3>(p[0], half_length - p[2], p[1]);
        },
        mesh);
    for (const auto &cell : mesh.active_cell_iterators())
      for (const auto &face : cell->face_iterators())
        if (face->at_boundary())
          {
            if (face->boundary_id() > free_surface)
              face->set_boundary_id(lateral_walls);
            else if (face->boundary_id() == drum_wall)
              face->set_all_manifold_ids(0);
          }
    mesh.set_manifold(0, dealii::CylindricalManifold<3>(dealii::Tensor<1, 3>({0.0, 1.0, 0.0}),
                                                        dealii::Point<3>()));
  }

  template <int dim>
  GridFunction<dim>::GridFunction(const Grid &grid, std::vector<double> values,
                                  unsigned int components)
      : dealii::Function<dim>(components)
      , grid(grid)
      , values(std::move(values))
      , stride(components)
  {
    const Coordinates expected = dim == 2 ? Coordinates::cross_section : Coordinates::volume;
    if (grid.coordinates != expected || this->values.size() != grid.n_nodes() * components)
      throw std::invalid_argument("GridFunction: values do not match the grid");
  }

  // Multilinear interpolation between the 2^dim nodes around p.
  template <int dim>
  double GridFunction<dim>::value(const dealii::Point<dim> &p, unsigned int component) const
  {
    std::array<std::size_t, dim> lower;
    std::array<double, dim> weight;
    for (int a = 0; a < dim; ++a)
      {
        const double f = (p[a] - grid.origin[a]) / grid.spacing;
        if (f < 0 || f > grid.n[a] - 1)
          return 0;
        lower[a] = std::min<std::size_t>(static_cast<std::size_t>(f), grid.n[a] - 2);
        weight[a] = f - lower[a];
      }
    double sum = 0;
    for (unsigned int corner = 0; corner < (1U << dim); ++corner)
      {
        double w = 1;
        std::size_t node = 0;
        for (int a = 0; a < dim; ++a)
          {
            const bool upper = (corner >> a) & 1U;
            w *= upper ? weight[a] : 1 - weight[a];
            node = node * grid.n[a] + lower[a] + upper;
          }
        sum += w * values[node * stride + component];
      }
    return sum;
  }

  template <int dim>
  BedProjection<dim>::BedProjection(const dealii::Triangulation<dim> &mesh, unsigned int degree)
      : degree(degree)
      , fe(degree)
      , mapping(degree + 1)
      , dof_handler(mesh)
  {
    setup_system();
    assemble_system();
  }

  template <int dim>
  void BedProjection<dim>::setup_system()
  {
    dof_handler.distribute_dofs(fe);
    dealii::DynamicSparsityPattern pattern(dof_handler.n_dofs());
    dealii::DoFTools::make_sparsity_pattern(dof_handler, pattern);
    sparsity_pattern.copy_from(pattern);
    mass_matrix.reinit(sparsity_pattern);
  }

  // The mass matrix M_ij = (phi_i, phi_j) over the bed, factorised once: every
  // projection is then one right-hand side and a pair of triangular solves.
  template <int dim>
  void BedProjection<dim>::assemble_system()
  {
    dealii::MatrixCreator::create_mass_matrix(mapping, dof_handler, dealii::QGauss<dim>(degree + 2),
                                              mass_matrix);
    mass_solver.initialize(mass_matrix);
  }

  // The right-hand side b_i = (f, phi_i), with quadrature of degree + 2
  // points per direction (f, from a grid, is only piecewise bilinear).
  template <int dim>
  dealii::Vector<double> BedProjection<dim>::project(const dealii::Function<dim> &field) const
  {
    const dealii::QGauss<dim> quadrature(degree + 2);
    dealii::FEValues<dim> fe_values(mapping, fe, quadrature,
                                    dealii::update_values | dealii::update_quadrature_points |
                                        dealii::update_JxW_values);
    dealii::Vector<double> rhs(dof_handler.n_dofs());
    dealii::Vector<double> cell_rhs(fe.n_dofs_per_cell());
    std::vector<dealii::types::global_dof_index> indices(fe.n_dofs_per_cell());
    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        fe_values.reinit(cell);
        cell_rhs = 0;
        for (const unsigned int q : fe_values.quadrature_point_indices())
          {
            const double f = field.value(fe_values.quadrature_point(q));
            for (const unsigned int i : fe_values.dof_indices())
              cell_rhs(i) += f * fe_values.shape_value(i, q) * fe_values.JxW(q);
          }
        cell->get_dof_indices(indices);
        for (unsigned int i = 0; i < indices.size(); ++i)
          rhs(indices[i]) += cell_rhs(i);
      }
    dealii::Vector<double> solution(dof_handler.n_dofs());
    mass_solver.vmult(solution, rhs);
    return solution;
  }

  template <int dim>
  double BedProjection<dim>::l2_error(const dealii::Function<dim> &field,
                                      const dealii::Vector<double> &projected) const
  {
    dealii::Vector<float> per_cell(dof_handler.get_triangulation().n_active_cells());
    dealii::VectorTools::integrate_difference(mapping, dof_handler, projected, field, per_cell,
                                              dealii::QGauss<dim>(degree + 3),
                                              dealii::VectorTools::L2_norm);
    return dealii::VectorTools::compute_global_error(dof_handler.get_triangulation(), per_cell,
                                                     dealii::VectorTools::L2_norm);
  }

  template <int dim>
  double BedProjection<dim>::integral(const dealii::Vector<double> &projected) const
  {
    const dealii::QGauss<dim> quadrature(degree + 2);
    dealii::FEValues<dim> fe_values(mapping, fe, quadrature,
                                    dealii::update_values | dealii::update_JxW_values);
    std::vector<double> values(quadrature.size());
    double sum = 0;
    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        fe_values.reinit(cell);
        fe_values.get_function_values(projected, values);
        for (const unsigned int q : fe_values.quadrature_point_indices())
          sum += values[q] * fe_values.JxW(q);
      }
    return sum;
  }

  template <int dim>
  void
  BedProjection<dim>::write_vtu(const std::filesystem::path &file,
                                const std::map<std::string, dealii::Vector<double>> &fields) const
  {
    dealii::DataOut<dim> data_out;
    data_out.attach_dof_handler(dof_handler);
    for (const auto &[name, values] : fields)
      data_out.add_data_vector(values, name);
    data_out.build_patches(mapping, degree, dealii::DataOut<dim>::curved_inner_cells);
    base::write_text_file_atomically(file, [&](std::ostream &out) { data_out.write_vtu(out); });
  }
  // b_i = (value(x, grad v(x)), phi_i), with v on another DoFHandler of the
  // same mesh, visited cell by cell alongside this one's.
  template <int dim>
  template <typename Value>
  dealii::Vector<double>
  BedProjection<dim>::project_with_gradient(const dealii::DoFHandler<dim> &other_dofs,
                                            const dealii::Vector<double> &other,
                                            Value &&value) const
  {
    const dealii::QGauss<dim> quadrature(degree + 2);
    dealii::FEValues<dim> fe_values(mapping, fe, quadrature,
                                    dealii::update_values | dealii::update_quadrature_points |
                                        dealii::update_JxW_values);
    dealii::FEValues<dim> other_values(mapping, other_dofs.get_fe(), quadrature,
                                       dealii::update_gradients);
    std::vector<dealii::Tensor<1, dim>> gradients(quadrature.size());
    dealii::Vector<double> rhs(dof_handler.n_dofs());
    std::vector<dealii::types::global_dof_index> indices(fe.n_dofs_per_cell());
    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        fe_values.reinit(cell);
        other_values.reinit(typename dealii::DoFHandler<dim>::active_cell_iterator(
            &dof_handler.get_triangulation(), cell->level(), cell->index(), &other_dofs));
        other_values.get_function_gradients(other, gradients);
        cell->get_dof_indices(indices);
        for (const unsigned int q : fe_values.quadrature_point_indices())
          {
            const double u = value(fe_values.quadrature_point(q), gradients[q]);
            for (const unsigned int i : fe_values.dof_indices())
              rhs(indices[i]) += u * fe_values.shape_value(i, q) * fe_values.JxW(q);
          }
      }
    dealii::Vector<double> solution(dof_handler.n_dofs());
    mass_solver.vmult(solution, rhs);
    return solution;
  }

  template <int dim>
  dealii::Vector<double>
  BedProjection<dim>::project_corrected(const dealii::Function<dim> &q_a,
                                        const dealii::DoFHandler<dim> &potential_dofs,
                                        const dealii::Vector<double> &phi, unsigned int axis) const
  {
    return project_with_gradient(
        potential_dofs, phi,
        [&](const dealii::Point<dim> &x, const dealii::Tensor<1, dim> &grad_phi) {
          return q_a.value(x) - grad_phi[axis];
        });
  }

  template <>
  dealii::Vector<double> BedProjection<2>::project_curl(const SolenoidalProjection &stream,
                                                        const dealii::Vector<double> &psi,
                                                        unsigned int component) const
  {
    return project_with_gradient(
        stream.dofs(), psi, [&](const dealii::Point<2> &, const dealii::Tensor<1, 2> &grad_psi) {
          return component == 0 ? grad_psi[1] : -grad_psi[0];
        });
  }

  template <int dim>
  WeakLerayProjection<dim>::WeakLerayProjection(const dealii::Triangulation<dim> &mesh,
                                                unsigned int degree)
      : degree(degree)
      , fe(degree)
      , mapping(degree + 1)
      , dof_handler(mesh)
  {
    dof_handler.distribute_dofs(fe);
    // The Neumann problem's solution is unique up to a constant: fix phi at
    // the first node.
    constraints.clear();
    constraints.add_line(0);
    constraints.close();
    dealii::DynamicSparsityPattern pattern(dof_handler.n_dofs());
    dealii::DoFTools::make_sparsity_pattern(dof_handler, pattern, constraints, false);
    sparsity_pattern.copy_from(pattern);
    stiffness_matrix.reinit(sparsity_pattern);

    dealii::MatrixCreator::create_laplace_matrix(
        mapping, dof_handler, dealii::QGauss<dim>(degree + 2), stiffness_matrix,
        static_cast<const dealii::Function<dim> *>(nullptr), constraints);
    solver.initialize(stiffness_matrix);
  }

  template <int dim>
  dealii::Vector<double>
  WeakLerayProjection<dim>::tested_flux(const std::vector<const dealii::Function<dim> *> &q,
                                        const dealii::Vector<double> *phi) const
  {
    if (q.size() != dim)
      throw std::invalid_argument("WeakLerayProjection: the flux needs dim components");
    const dealii::QGauss<dim> quadrature(degree + 2);
    dealii::FEValues<dim> fe_values(mapping, fe, quadrature,
                                    dealii::update_gradients | dealii::update_quadrature_points |
                                        dealii::update_JxW_values);
    std::vector<dealii::Tensor<1, dim>> gradients(quadrature.size());
    std::vector<dealii::types::global_dof_index> indices(fe.n_dofs_per_cell());
    dealii::Vector<double> tested(dof_handler.n_dofs());
    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        fe_values.reinit(cell);
        if (phi)
          fe_values.get_function_gradients(*phi, gradients);
        cell->get_dof_indices(indices);
        for (const unsigned int k : fe_values.quadrature_point_indices())
          {
            dealii::Tensor<1, dim> flux;
            for (unsigned int a = 0; a < dim; ++a)
              flux[a] = q[a]->value(fe_values.quadrature_point(k)) - (phi ? gradients[k][a] : 0.0);
            for (const unsigned int i : fe_values.dof_indices())
              tested(indices[i]) += flux * fe_values.shape_grad(i, k) * fe_values.JxW(k);
          }
      }
    return tested;
  }

  template <int dim>
  dealii::Vector<double>
  WeakLerayProjection<dim>::potential(const std::vector<const dealii::Function<dim> *> &q) const
  {
    dealii::Vector<double> rhs = tested_flux(q, nullptr);
    constraints.condense(rhs);
    dealii::Vector<double> phi(dof_handler.n_dofs());
    solver.vmult(phi, rhs);
    constraints.distribute(phi);
    return phi;
  }

  template <int dim>
  double
  WeakLerayProjection<dim>::weak_divergence(const std::vector<const dealii::Function<dim> *> &q,
                                            const dealii::Vector<double> &phi) const
  {
    const double scale = tested_flux(q, nullptr).linfty_norm();
    return scale > 0 ? tested_flux(q, &phi).linfty_norm() / scale : 0;
  }

  template class GridFunction<2>;
  template class GridFunction<3>;
  template class BedProjection<2>;
  template class BedProjection<3>;
  template class WeakLerayProjection<2>;
  template class WeakLerayProjection<3>;

  SolenoidalProjection::SolenoidalProjection(const dealii::Triangulation<2> &mesh,
                                             unsigned int degree)
      : degree(degree)
      , fe(degree + 1)
      , mapping(degree + 1)
      , dof_handler(mesh)
  {
    setup_system();
    assemble_system();
  }

  // psi = 0 on the drum wall and on the free surface: the boundary is one
  // closed curve, on which a stream function of a field without normal flux
  // is constant.
  void SolenoidalProjection::setup_system()
  {
    dof_handler.distribute_dofs(fe);
    constraints.clear();
    // psi continuous across refined faces, so that curl psi keeps its
    // normal component continuous there.
    dealii::DoFTools::make_hanging_node_constraints(dof_handler, constraints);
    for (const dealii::types::boundary_id boundary : {drum_wall, free_surface})
      dealii::VectorTools::interpolate_boundary_values(
          mapping, dof_handler, boundary, dealii::Functions::ZeroFunction<2>(), constraints);
    constraints.close();
    dealii::DynamicSparsityPattern pattern(dof_handler.n_dofs());
    dealii::DoFTools::make_sparsity_pattern(dof_handler, pattern, constraints, false);
    sparsity_pattern.copy_from(pattern);
    stiffness_matrix.reinit(sparsity_pattern);
  }

  // A_ij = (grad phi_i, grad phi_j) = (curl phi_i, curl phi_j), with the
  // boundary rows eliminated, factorised once.
  void SolenoidalProjection::assemble_system()
  {
    dealii::MatrixCreator::create_laplace_matrix(
        mapping, dof_handler, dealii::QGauss<2>(degree + 2), stiffness_matrix,
        static_cast<const dealii::Function<2> *>(nullptr), constraints);
    solver.initialize(stiffness_matrix);
  }

  // b_i = (q, curl phi_i) = int q_x d phi_i/dz - q_z d phi_i/dx.
  dealii::Vector<double> SolenoidalProjection::project(const dealii::Function<2> &q_x,
                                                       const dealii::Function<2> &q_z) const
  {
    const dealii::QGauss<2> quadrature(degree + 2);
    dealii::FEValues<2> fe_values(mapping, fe, quadrature,
                                  dealii::update_gradients | dealii::update_quadrature_points |
                                      dealii::update_JxW_values);
    const unsigned int n = fe.n_dofs_per_cell();
    dealii::Vector<double> cell_rhs(n);
    std::vector<dealii::types::global_dof_index> indices(n);
    dealii::Vector<double> rhs(dof_handler.n_dofs());
    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        fe_values.reinit(cell);
        cell_rhs = 0;
        for (const unsigned int q : fe_values.quadrature_point_indices())
          {
            const dealii::Point<2> &x = fe_values.quadrature_point(q);
            const double fx = q_x.value(x), fz = q_z.value(x);
            for (const unsigned int i : fe_values.dof_indices())
              {
                const dealii::Tensor<1, 2> grad = fe_values.shape_grad(i, q);
                cell_rhs(i) += (fx * grad[1] - fz * grad[0]) * fe_values.JxW(q);
              }
          }
        cell->get_dof_indices(indices);
        constraints.distribute_local_to_global(cell_rhs, indices, rhs);
      }
    dealii::Vector<double> psi(dof_handler.n_dofs());
    solver.vmult(psi, rhs);
    constraints.distribute(psi);
    return psi;
  }

  double SolenoidalProjection::l2_distance(const dealii::Vector<double> &psi,
                                           const dealii::Function<2> &q_x,
                                           const dealii::Function<2> &q_z) const
  {
    const dealii::QGauss<2> quadrature(degree + 3);
    dealii::FEValues<2> fe_values(mapping, fe, quadrature,
                                  dealii::update_gradients | dealii::update_quadrature_points |
                                      dealii::update_JxW_values);
    std::vector<dealii::Tensor<1, 2>> gradients(quadrature.size());
    double sum = 0;
    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        fe_values.reinit(cell);
        fe_values.get_function_gradients(psi, gradients);
        for (const unsigned int q : fe_values.quadrature_point_indices())
          {
            const dealii::Point<2> &x = fe_values.quadrature_point(q);
            const double ex = gradients[q][1] - q_x.value(x);
            const double ez = -gradients[q][0] - q_z.value(x);
            sum += (ex * ex + ez * ez) * fe_values.JxW(q);
          }
      }
    return std::sqrt(sum);
  }

  namespace
  {
    /// The defect of a flux whose value and divergence at a quadrature point
    /// come from @p evaluate(fe_values, fe_face_values or nullptr, q) on each
    /// cell and boundary face of @p dofs.
    template <typename CellFlux, typename FaceFlux>
    FluxDefect defect_of(const dealii::Mapping<2> &mapping, const dealii::DoFHandler<2> &dofs,
                         unsigned int quadrature_degree, double radius, CellFlux &&cell_flux,
                         FaceFlux &&face_flux)
    {
      const dealii::QGauss<2> quadrature(quadrature_degree);
      const dealii::QGauss<1> face_quadrature(quadrature_degree);
      dealii::FEValues<2> fe_values(mapping, dofs.get_fe(), quadrature,
                                    dealii::update_values | dealii::update_gradients |
                                        dealii::update_hessians | dealii::update_JxW_values);
      dealii::FEFaceValues<2> face_values(mapping, dofs.get_fe(), face_quadrature,
                                          dealii::update_values | dealii::update_gradients |
                                              dealii::update_normal_vectors |
                                              dealii::update_JxW_values);
      double divergence = 0, magnitude = 0, normal = 0, boundary = 0;
      for (const auto &cell : dofs.active_cell_iterators())
        {
          fe_values.reinit(cell);
          const auto [flux, div] = cell_flux(fe_values, cell);
          for (const unsigned int q : fe_values.quadrature_point_indices())
            {
              divergence += div[q] * div[q] * fe_values.JxW(q);
              magnitude += flux[q].norm_square() * fe_values.JxW(q);
            }
          for (const unsigned int f : cell->face_indices())
            if (cell->face(f)->at_boundary())
              {
                face_values.reinit(cell, f);
                const auto values = face_flux(face_values, cell);
                for (const unsigned int q : face_values.quadrature_point_indices())
                  {
                    const double across = values[q] * face_values.normal_vector(q);
                    normal += across * across * face_values.JxW(q);
                    boundary += values[q].norm_square() * face_values.JxW(q);
                  }
              }
        }
      FluxDefect result;
      result.divergence = magnitude > 0 ? std::sqrt(divergence / magnitude) * radius : 0;
      result.boundary_flux = boundary > 0 ? std::sqrt(normal / boundary) : 0;
      return result;
    }

    double radius_of(const dealii::DoFHandler<2> &dofs)
    {
      double radius = 0;
      for (const auto &vertex : dofs.get_triangulation().get_vertices())
        radius = std::max(radius, vertex.norm());
      return radius;
    }
  } // namespace

  FluxDefect SolenoidalProjection::defect(const dealii::Vector<double> &psi) const
  {
    using Values = std::vector<dealii::Tensor<1, 2>>;
    auto curl = [](const std::vector<dealii::Tensor<1, 2>> &gradients) {
      Values flux(gradients.size());
      for (std::size_t q = 0; q < gradients.size(); ++q)
        flux[q] = dealii::Tensor<1, 2>({gradients[q][1], -gradients[q][0]});
      return flux;
    };
    return defect_of(
        mapping, dof_handler, degree + 3, radius_of(dof_handler),
        [&](const dealii::FEValues<2> &values, const auto &) {
          std::vector<dealii::Tensor<1, 2>> gradients(values.n_quadrature_points);
          std::vector<dealii::Tensor<2, 2>> hessians(values.n_quadrature_points);
          values.get_function_gradients(psi, gradients);
          values.get_function_hessians(psi, hessians);
          std::vector<double> divergence(values.n_quadrature_points);
          for (std::size_t q = 0; q < divergence.size(); ++q)
            divergence[q] = hessians[q][0][1] - hessians[q][1][0];
          return std::pair{curl(gradients), divergence};
        },
        [&](const dealii::FEFaceValues<2> &values, const auto &) {
          std::vector<dealii::Tensor<1, 2>> gradients(values.n_quadrature_points);
          values.get_function_gradients(psi, gradients);
          return curl(gradients);
        });
  }

  FluxDefect flux_defect(const BedProjection<2> &projection, const dealii::Vector<double> &q_x,
                         const dealii::Vector<double> &q_z)
  {
    using Values = std::vector<dealii::Tensor<1, 2>>;
    auto both = [&](const auto &values) {
      const unsigned int n = values.n_quadrature_points;
      std::vector<double> x(n), z(n);
      values.get_function_values(q_x, x);
      values.get_function_values(q_z, z);
      Values flux(n);
      for (unsigned int q = 0; q < n; ++q)
        flux[q] = dealii::Tensor<1, 2>({x[q], z[q]});
      return flux;
    };
    return defect_of(
        projection.mapping_of_the_bed(), projection.dofs(), projection.element_degree() + 3,
        radius_of(projection.dofs()),
        [&](const dealii::FEValues<2> &values, const auto &) {
          const unsigned int n = values.n_quadrature_points;
          std::vector<dealii::Tensor<1, 2>> grad_x(n), grad_z(n);
          values.get_function_gradients(q_x, grad_x);
          values.get_function_gradients(q_z, grad_z);
          std::vector<double> divergence(n);
          for (unsigned int q = 0; q < n; ++q)
            divergence[q] = grad_x[q][0] + grad_z[q][1];
          return std::pair{both(values), divergence};
        },
        [&](const dealii::FEFaceValues<2> &values, const auto &) { return both(values); });
  }
  FieldFunction::FieldFunction(const dealii::DoFHandler<2> &dofs,
                               const dealii::Vector<double> &values,
                               const dealii::Mapping<2> &mapping)
      : dofs(dofs)
      , values(values)
      , cache(dofs.get_triangulation(), mapping)
      , hint(dofs.get_triangulation().begin_active())
      , dof_indices(dofs.get_fe().n_dofs_per_cell())
  {
  }

  double FieldFunction::value(const dealii::Point<2> &p, unsigned int) const
  {
    const auto [cell, unit] = dealii::GridTools::find_active_cell_around_point(cache, p, hint);
    if (cell.state() != dealii::IteratorState::valid)
      throw std::runtime_error("FieldFunction: the point (" + std::to_string(p[0]) + ", " +
                               std::to_string(p[1]) + ") is outside the bed");
    hint = cell;
    dealii::DoFHandler<2>::active_cell_iterator(&dofs.get_triangulation(), cell->level(),
                                                cell->index(), &dofs)
        ->get_dof_indices(dof_indices);
    double result = 0;
    for (unsigned int i = 0; i < dof_indices.size(); ++i)
      result += values(dof_indices[i]) * dofs.get_fe().shape_value(i, unit);
    return result;
  }

} // namespace coupling
