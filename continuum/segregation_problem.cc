#include <continuum/segregation_problem.h>

#include <base/input_error.h>
#include <base/range.h>

#include <deal.II/base/function_lib.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/petsc_precondition.h>
#include <deal.II/lac/petsc_solver.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparsity_tools.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/data_postprocessor.h>
#include <deal.II/numerics/vector_tools.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace continuum
{
  using namespace dealii;

  namespace
  {
    /// Bad input (base::InputError, exit status 2 in run_case) unless
    /// @p condition: "KEY = VALUE is outside the allowed range ALLOWED".
    void require(bool condition, const std::string &key, double value, const std::string &allowed)
    {
      if (!condition)
        throw base::InputError(key + " = " + base::format_number(value) +
                               " is outside the allowed range " + allowed);
    }

    /// The SUPG parameter of Brooks and Hughes for elements of size @p h
    /// (the cell's width over the degree): tau = h / (2|u|) (coth Pe - 1/Pe),
    /// Pe = |u| h / (2 D), which makes linear elements nodally exact in 1-D
    /// steady advection-diffusion.
    double supg_parameter(double speed, double diffusivity, double h)
    {
      if (speed == 0)
        return 0;
      if (!(diffusivity > 0))
        return h / (2 * speed);
      const double peclet = speed * h / (2 * diffusivity);
      const double upwinding = peclet < 1e-3 ? peclet / 3 : 1 / std::tanh(peclet) - 1 / peclet;
      return h / (2 * speed) * upwinding;
    }

    /// The cell's width over the element degree, the h of the stabilisation:
    /// the diameter over sqrt 2 in 2-D, that of the smallest face in 3-D.
    /// Both are the side of a square or a cube. On the drum's mesh of cells
    /// long along the axis, where the extruded kinematics do not vary, the
    /// smallest face is the cross-section's cell: h is the length over which
    /// the flow varies, not the cell's length along the axis, and a run with
    /// nothing varying along the axis is the 2-D one.
    template <int dim, class CellIterator>
    double cell_width(const CellIterator &cell, unsigned int degree)
    {
      double diameter = cell->diameter();
      if constexpr (dim == 3)
        for (const unsigned int face : cell->face_indices())
          diameter = std::min(diameter, cell->face(face)->diameter());
      return diameter / std::sqrt(2.0) / degree;
    }

    /// u = e_y x grad psi: (d psi/dy, -d psi/dx) in deal.II's 2-D x-y (the
    /// lab's x-z), (d psi/dz, 0, -d psi/dx) in 3-D.
    template <int dim>
    Tensor<1, dim> velocity_of_stream_function(const Tensor<1, dim> &gradient)
    {
      Tensor<1, dim> u;
      u[0] = gradient[dim - 1];
      u[dim - 1] = -gradient[0];
      return u;
    }

    /// The antisymmetric s_kj of F_k = gammadot c_k sum_j s_kj c_j e.
    std::vector<std::vector<double>> make_segregation_matrix(const SegregationParameters &p)
    {
      const unsigned int n = p.n_classes();
      std::vector<std::vector<double>> s(n, std::vector<double>(n, 0.0));
      if (p.closure == SegregationClosure::bidisperse)
        {
          s[1][0] = p.segregation_length;
          s[0][1] = -p.segregation_length;
          return s;
        }
      std::vector<double> profile(n);
      for (unsigned int k = 0; k < n; ++k)
        profile[k] = std::log(p.diameters[k]);
      if (p.closure == SegregationClosure::per_class)
        {
          const double scale =
              (profile[n - 1] - profile[0]) / (p.class_profile[n - 1] - p.class_profile[0]);
          for (unsigned int k = 0; k < n; ++k)
            profile[k] = scale * p.class_profile[k];
        }
      for (unsigned int k = 0; k < n; ++k)
        for (unsigned int j = 0; j < n; ++j)
          s[k][j] = p.segregation_length * (profile[k] - profile[j]);
      return s;
    }

    /// The values f(x, k) of a function given class by class, as a
    /// function of one component per class.
    template <int dim>
    class PerClass : public Function<dim>
    {
    public:
      PerClass(const Function<dim> &f, unsigned int n_classes, int only = -1)
          : Function<dim>(n_classes)
          , f(f)
          , only(only)
      {
      }
      double value(const Point<dim> &p, unsigned int k) const override
      {
        return only < 0 || int(k) == only ? f.value(p, k) : 0.0;
      }

    private:
      const Function<dim> &f;
      int only;
    };

    /// dbar = sum_k d_k c_k, for the output.
    template <int dim>
    class MeanDiameter : public DataPostprocessorScalar<dim>
    {
    public:
      explicit MeanDiameter(std::vector<double> diameters)
          : DataPostprocessorScalar<dim>("mean_diameter", update_values)
          , diameters(std::move(diameters))
      {
      }
      void evaluate_vector_field(const DataPostprocessorInputs::Vector<dim> &inputs,
                                 std::vector<Vector<double>> &computed) const override
      {
        for (unsigned int q = 0; q < computed.size(); ++q)
          {
            computed[q](0) = 0;
            for (unsigned int k = 0; k < diameters.size(); ++k)
              computed[q](0) += diameters[k] * inputs.solution_values[q](k);
          }
      }

    private:
      std::vector<double> diameters;
    };
  } // namespace

  void SegregationParameters::validate() const
  {
    require(!diameters.empty(), "Sample/Number of size classes", 0, "[1, inf)");
    for (const double d : diameters)
      require(d > 0, "the class diameters (Sample/Minimum diameter, Sample/Size ratio)", d,
              "(0, inf) m");
    if (closure == SegregationClosure::bidisperse)
      {
        require(diameters.size() == 2, "Sample/Number of size classes", diameters.size(),
                "[2, 2] for the bidisperse closure");
        require(diameters[1] > diameters[0], "the large class's diameter (Sample/Size ratio)",
                diameters[1], "(d_small, inf) for the bidisperse closure");
      }
    if (closure == SegregationClosure::per_class)
      {
        require(class_profile.size() == diameters.size(), "Continuum/Class segregation profile",
                class_profile.size(), "one value per size class");
        for (const double p : class_profile)
          require(std::isfinite(p), "Continuum/Class segregation profile", p, "finite values");
        require(diameters.size() >= 2 && class_profile.back() != class_profile.front() &&
                    diameters.back() != diameters.front(),
                "Continuum/Class segregation profile (last - first)",
                class_profile.back() - class_profile.front(),
                "nonzero, with two classes of different diameters at least");
      }
    require(segregation_length >= 0,
            "the segregation length S (Continuum/Segregation coefficient, or the fit's)",
            segregation_length, "[0, inf) m");
    require(diffusion_coefficient >= 0, "Continuum/Diffusion coefficient", diffusion_coefficient,
            "[0, inf)");
    require(minimum_diffusivity >= 0, "Continuum/Minimum diffusivity", minimum_diffusivity,
            "[0, inf) m^2/s");
    require(maximum_viscosity_coefficient >= 0,
            "SegregationParameters::maximum_viscosity_coefficient", maximum_viscosity_coefficient,
            "[0, inf)");
    require(residual_viscosity_coefficient >= 0,
            "SegregationParameters::residual_viscosity_coefficient", residual_viscosity_coefficient,
            "[0, inf)");
    require(degree >= 1 && degree <= 4, "Continuum/Element degree", degree, "[1, 4]");
    require(time_step > 0, "Continuum/Time step", time_step, "(0, inf) s");
    require(nonlinear_tolerance > 0, "Continuum/Nonlinear tolerance", nonlinear_tolerance,
            "(0, inf)");
    require(max_nonlinear_iterations >= 1, "SegregationParameters::max_nonlinear_iterations",
            max_nonlinear_iterations, "[1, inf)");
    require(linear_tolerance > 0 && linear_tolerance < 1, "SegregationParameters::linear_tolerance",
            linear_tolerance, "(0, 1)");
    require(newton_forcing_term > 0 && newton_forcing_term < 1, "Continuum/Newton forcing term",
            newton_forcing_term, "(0, 1)");
  }

  template <int dim>
  SegregationProblem<dim>::SegregationProblem(
      const SegregationParameters &parameters_in,
      const std::function<void(Triangulation<dim> &)> &make_mesh, MPI_Comm communicator_in)
      : communicator(communicator_in)
      , parameters((parameters_in.validate(), parameters_in))
      , segregation_matrix(make_segregation_matrix(parameters))
      , triangulation(communicator)
      , fe(FE_Q<dim>(parameters.degree), parameters.n_classes())
      , mapping(parameters.degree + 1)
      , dof_handler(triangulation)
      , stream_fe(parameters.degree + 1)
      , field_fe(parameters.degree)
      , stream_dofs(kinematics_triangulation)
      , field_dofs(kinematics_triangulation)
  {
    make_mesh(triangulation);
    make_mesh(kinematics_triangulation);
    AssertThrow(triangulation.n_active_cells() == kinematics_triangulation.n_active_cells(),
                ExcMessage("make_mesh built two different meshes"));
    setup_system();
  }

  /// The degrees of freedom of the concentrations (one component per class,
  /// numbered node by node, which suits ILU) and of the kinematic fields,
  /// the sparsity (every class couples to every other through F) and the
  /// vectors.
  template <int dim>
  void SegregationProblem<dim>::setup_system()
  {
    dof_handler.distribute_dofs(fe);
    locally_owned_dofs = dof_handler.locally_owned_dofs();
    DoFTools::extract_locally_relevant_dofs(dof_handler, locally_relevant_dofs);
    setup_constraints();

    DynamicSparsityPattern pattern(locally_relevant_dofs);
    DoFTools::make_sparsity_pattern(dof_handler, pattern, constraints, false);
    SparsityTools::distribute_sparsity_pattern(pattern, locally_owned_dofs, communicator,
                                               locally_relevant_dofs);
    system_matrix.reinit(locally_owned_dofs, locally_owned_dofs, pattern, communicator);

    for (auto *vector : {&solution, &old_solution, &iterate})
      vector->reinit(locally_owned_dofs, locally_relevant_dofs, communicator);
    system_rhs.reinit(locally_owned_dofs, communicator);
    artificial_viscosity.reinit(triangulation.n_active_cells());

    stream_dofs.distribute_dofs(stream_fe);
    field_dofs.distribute_dofs(field_fe);
    stream_function.reinit(stream_dofs.n_dofs());
    shear_rate.reinit(field_dofs.n_dofs());
  }

  /// No flux needs no constraint (it is the natural condition of the
  /// conservative weak form below); hanging nodes of a locally refined mesh
  /// and fixed concentrations are constraints.
  template <int dim>
  void SegregationProblem<dim>::setup_constraints()
  {
    constraints.clear();
    constraints.reinit(locally_relevant_dofs);
    DoFTools::make_hanging_node_constraints(dof_handler, constraints);
    for (const auto &[boundary, values] : fixed_concentrations)
      VectorTools::interpolate_boundary_values(
          mapping, dof_handler, boundary, Functions::ConstantFunction<dim>(values), constraints);
    constraints.close();
  }

  template <int dim>
  void SegregationProblem<dim>::set_kinematics(const Kinematics<dim> &kinematics)
  {
    AssertThrow(kinematics.stream_function && kinematics.shear_rate,
                ExcMessage("the kinematics need a stream function and a shear rate"));
    // Interpolated, then made continuous across refined faces: psi_h must be
    // conforming for (u, grad v) = 0.
    AffineConstraints<double> stream_hanging_nodes, field_hanging_nodes;
    DoFTools::make_hanging_node_constraints(stream_dofs, stream_hanging_nodes);
    DoFTools::make_hanging_node_constraints(field_dofs, field_hanging_nodes);
    stream_hanging_nodes.close();
    field_hanging_nodes.close();
    VectorTools::interpolate(mapping, stream_dofs, *kinematics.stream_function, stream_function);
    stream_hanging_nodes.distribute(stream_function);
    VectorTools::interpolate(mapping, field_dofs, *kinematics.shear_rate, shear_rate);
    field_hanging_nodes.distribute(shear_rate);
    surface_normal = kinematics.surface_normal / kinematics.surface_normal.norm();
    pressure.reinit(kinematics.pressure ? field_dofs.n_dofs() : 0);
    if (kinematics.pressure)
      {
        VectorTools::interpolate(mapping, field_dofs, *kinematics.pressure, pressure);
        field_hanging_nodes.distribute(pressure);
      }
    pressure_gradient_scale = kinematics.pressure_gradient_scale;
    tabulate_flow();
  }

  template <int dim>
  void SegregationProblem<dim>::set_initial_concentrations(const Function<dim> &initial)
  {
    PETScWrappers::MPI::Vector owned(locally_owned_dofs, communicator);
    VectorTools::interpolate(mapping, dof_handler, PerClass<dim>(initial, parameters.n_classes()),
                             owned);
    constraints.distribute(owned);
    solution = owned;
    old_solution = owned;
    current_time = 0;
    timestep_number = 0;
  }

  template <int dim>
  void SegregationProblem<dim>::set_source(Function<dim> &source_in)
  {
    source = &source_in;
  }

  template <int dim>
  void SegregationProblem<dim>::fix_concentrations(types::boundary_id boundary,
                                                   std::vector<double> values)
  {
    AssertThrow(values.size() == parameters.n_classes(),
                ExcMessage("one fixed concentration per class"));
    fixed_concentrations[boundary] = std::move(values);
    setup_constraints();
  }

  template <int dim>
  QGauss<dim> SegregationProblem<dim>::cell_quadrature() const
  {
    return QGauss<dim>(fe.degree + 1);
  }

  /// u = e_y x grad psi_h, gammadot_h clipped at zero, and e, evaluated on
  /// the serial copy of the mesh that holds the kinematic fields.
  template <int dim>
  void SegregationProblem<dim>::tabulate_flow()
  {
    const QGauss<dim> quadrature = cell_quadrature();
    const unsigned int n_q = quadrature.size();
    FEValues<dim> stream_values(mapping, stream_fe, quadrature, update_gradients);
    FEValues<dim> field_values(mapping, field_fe, quadrature, update_values | update_gradients);
    std::vector<Tensor<1, dim>> psi_gradients(n_q), gamma_gradients(n_q), p_gradients(n_q);
    std::vector<double> gamma_values(n_q);
    const bool with_pressure = pressure.size() > 0;
    const Tensor<1, dim> &n = surface_normal;
    flow_at_points.assign(triangulation.n_active_cells() * n_q, FlowAtPoint());
    largest_shear_rate = 0;
    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        if (!cell->is_locally_owned())
          continue;
        stream_values.reinit(typename DoFHandler<dim>::active_cell_iterator(
            &kinematics_triangulation, cell->level(), cell->index(), &stream_dofs));
        field_values.reinit(typename DoFHandler<dim>::active_cell_iterator(
            &kinematics_triangulation, cell->level(), cell->index(), &field_dofs));
        stream_values.get_function_gradients(stream_function, psi_gradients);
        field_values.get_function_values(shear_rate, gamma_values);
        field_values.get_function_gradients(shear_rate, gamma_gradients);
        if (with_pressure)
          field_values.get_function_gradients(pressure, p_gradients);
        FlowAtPoint *flow = &flow_at_points[cell->active_cell_index() * n_q];
        for (unsigned int q = 0; q < n_q; ++q)
          {
            flow[q].velocity = velocity_of_stream_function(psi_gradients[q]);
            flow[q].shear_rate = std::max(gamma_values[q], 0.0);
            flow[q].shear_rate_gradient =
                gamma_values[q] > 0 ? gamma_gradients[q] : Tensor<1, dim>();
            flow[q].direction = n;
            const Tensor<1, dim> down = -p_gradients[q] + pressure_gradient_scale * n;
            if (with_pressure && down.norm() > 0)
              flow[q].direction = down / down.norm();
            largest_shear_rate = std::max(largest_shear_rate, flow[q].shear_rate);
          }
      }
    largest_shear_rate = Utilities::MPI::max(largest_shear_rate, communicator);
  }

  template <int dim>
  const typename SegregationProblem<dim>::FlowAtPoint *
  SegregationProblem<dim>::flow_in(const typename DoFHandler<dim>::active_cell_iterator &cell) const
  {
    AssertThrow(!flow_at_points.empty(), ExcMessage("set_kinematics must come before a step"));
    // The points per cell, without building the quadrature in the hot loop.
    const std::size_t per_cell = flow_at_points.size() / triangulation.n_active_cells();
    return &flow_at_points[cell->active_cell_index() * per_cell];
  }

  /// The classes share one scalar element, so their values at the
  /// quadrature points come from the scalar shape functions and the cell's
  /// nodal values: cheaper than the FESystem's FEValues, which tabulates
  /// every shape function once per class.
  template <int dim>
  struct SegregationProblem<dim>::CellConcentrations
  {
    CellConcentrations(const FESystem<dim> &fe, unsigned int n_q)
        : n_classes(fe.n_components())
        , n_nodes(fe.base_element(0).n_dofs_per_cell())
        , nodal(fe.n_dofs_per_cell())
        , dof_of(n_nodes, std::vector<unsigned int>(n_classes))
        , values(n_q, std::vector<double>(n_classes))
        , gradients(n_q, std::vector<Tensor<1, dim>>(n_classes))
        , laplacians(n_q, std::vector<double>(n_classes))
    {
      for (unsigned int a = 0; a < n_nodes; ++a)
        for (unsigned int k = 0; k < n_classes; ++k)
          dof_of[a][k] = fe.component_to_system_index(k, a);
    }

    /// @p scalar_values reinitialised on @p cell; laplacians only if it
    /// holds hessians.
    template <typename VectorType>
    void evaluate(const FEValues<dim> &scalar_values,
                  const typename DoFHandler<dim>::active_cell_iterator &cell,
                  const VectorType &vector, bool with_laplacians)
    {
      cell->get_dof_values(vector, nodal);
      for (unsigned int q = 0; q < values.size(); ++q)
        {
          std::fill(values[q].begin(), values[q].end(), 0.0);
          std::fill(gradients[q].begin(), gradients[q].end(), Tensor<1, dim>());
          std::fill(laplacians[q].begin(), laplacians[q].end(), 0.0);
          for (unsigned int a = 0; a < n_nodes; ++a)
            {
              const double phi = scalar_values.shape_value(a, q);
              const Tensor<1, dim> &grad_phi = scalar_values.shape_grad(a, q);
              const double laplacian_phi =
                  with_laplacians ? trace(scalar_values.shape_hessian(a, q)) : 0.0;
              for (unsigned int k = 0; k < n_classes; ++k)
                {
                  const double c = nodal(dof_of[a][k]);
                  values[q][k] += phi * c;
                  gradients[q][k] += c * grad_phi;
                  laplacians[q][k] += laplacian_phi * c;
                }
            }
        }
    }

    const unsigned int n_classes, n_nodes;
    Vector<double> nodal;
    std::vector<std::vector<unsigned int>> dof_of; // [node][class] -> cell dof
    std::vector<std::vector<double>> values;       // [q][class]
    std::vector<std::vector<Tensor<1, dim>>> gradients;
    std::vector<std::vector<double>> laplacians;
  };

  /// The closure at a point: with dbar = sum_j d_j c_j,
  /// @f[ D = A \dot\gamma \bar d^2 + D_{min}, \qquad
  ///     F_k = \dot\gamma c_k g_k e, \quad g_k = \sum_j s_{kj} c_j, @f]
  /// and, for the SUPG residual, div F_k = e . grad(gammadot c_k g_k), which
  /// leaves out gammadot c_k g_k div e (zero for the surface normal). Both
  /// sum to zero over k for any c, as s_kj is antisymmetric.
  template <int dim>
  void SegregationProblem<dim>::evaluate_state(const std::vector<double> &c,
                                               const std::vector<Tensor<1, dim>> &c_gradients,
                                               const FlowAtPoint &flow, PointState &state) const
  {
    const unsigned int n = parameters.n_classes();
    double mean_diameter = 0;
    Tensor<1, dim> mean_diameter_gradient;
    for (unsigned int j = 0; j < n; ++j)
      {
        mean_diameter += parameters.diameters[j] * c[j];
        mean_diameter_gradient += parameters.diameters[j] * c_gradients[j];
      }
    const double A = parameters.diffusion_coefficient;
    const double gamma = flow.shear_rate;
    state.mean_diameter = mean_diameter;
    state.diffusivity = A * gamma * mean_diameter * mean_diameter + parameters.minimum_diffusivity;
    state.diffusivity_gradient = A * (mean_diameter * mean_diameter * flow.shear_rate_gradient +
                                      2 * gamma * mean_diameter * mean_diameter_gradient);

    state.g.assign(n, 0.0);
    state.g_gradient.assign(n, Tensor<1, dim>());
    state.flux.resize(n);
    state.flux_divergence.resize(n);
    for (unsigned int k = 0; k < n; ++k)
      {
        for (unsigned int j = 0; j < n; ++j)
          {
            state.g[k] += segregation_matrix[k][j] * c[j];
            state.g_gradient[k] += segregation_matrix[k][j] * c_gradients[j];
          }
        state.flux[k] = gamma * c[k] * state.g[k] * flow.direction;
        state.flux_divergence[k] =
            flow.direction * (c[k] * state.g[k] * flow.shear_rate_gradient +
                              gamma * (state.g[k] * c_gradients[k] + c[k] * state.g_gradient[k]));
      }
  }

  /// The weak form of one step, in conservation form and with no boundary
  /// terms (no flux), for test functions v and, with SUPG, the streamline
  /// test functions v + tau u . grad v; theta = 1 (BDF) or 1/2 (CN):
  /// @f[
  ///   (a_0 c^{n+1} - h^n, v + \tau u\cdot\nabla v)
  ///   + \theta\big[-(u c + F, \nabla v) + (D \nabla c, \nabla v)
  ///     + (\tau u\cdot\nabla v,\; u\cdot\nabla c + \nabla\cdot F
  ///        - \nabla\cdot(D\nabla c) - s)\big]^{n+1} = -(1-\theta)[\dots]^n,
  /// @f]
  /// a_0 c^{n+1} - h^n = (c^{n+1} - c^n)/dt (CN, and BDF2's first step) or
  /// (3 c^{n+1} - 4 c^n + c^{n-1}) / (2 dt). At n+1, D comes from the
  /// iterate c^m, and the bilinear F(c) = F(c, c) is linearised about it,
  /// F(c) ~ F(c, c^m) + F(c^m, c) - F(c^m, c^m), and div F likewise: the
  /// Jacobian terms couple the classes; so does D's, d D / d c_l = 2 A
  /// gammadot dbar d_l. Summed over the classes, these terms vanish (s_kj is
  /// antisymmetric; D's multiplies grad sum c = 0), and the rest is the
  /// equation of sum c,
  /// with sum c = 1 a solution (u is divergence-free on the mesh, the SUPG
  /// weight is the same for all classes): the solved concentrations keep
  /// sum c_k = 1 to the linear solver's tolerance. For degree 1 the residual's
  /// second derivatives are left out, as usual (they vanish on affine
  /// cells). Gauss quadrature of degree + 1 points integrates
  /// (u, grad v) exactly in 2-D, where its integrand in reference
  /// coordinates is a polynomial whatever the mapping.
  template <int dim>
  void SegregationProblem<dim>::assemble_system()
  {
    const unsigned int n_classes = parameters.n_classes();
    AssemblyScratch scratch;
    scratch.supg = parameters.stabilisation == Stabilisation::supg;
    scratch.crank_nicolson = parameters.time_scheme == TimeScheme::crank_nicolson;
    scratch.bdf2 = !scratch.crank_nicolson && timestep_number > 0;
    scratch.dt = parameters.time_step;
    scratch.a0 = scratch.bdf2 ? 1.5 / scratch.dt : 1 / scratch.dt;
    scratch.theta = scratch.crank_nicolson ? 0.5 : 1.0;
    const bool crank_nicolson = scratch.crank_nicolson, bdf2 = scratch.bdf2;

    const QGauss<dim> quadrature = cell_quadrature();
    const bool second_derivatives = scratch.second_derivatives = scratch.supg && fe.degree > 1;
    FEValues<dim> fe_values(mapping, fe.base_element(0), quadrature,
                            update_values | update_gradients | update_quadrature_points |
                                update_JxW_values |
                                (second_derivatives ? update_hessians : update_default));
    const unsigned int n_dofs = fe.n_dofs_per_cell(), n_q = quadrature.size();
    CellConcentrations next(fe, n_q), now(fe, n_q), before(fe, n_q);
    const unsigned int n_nodes = next.n_nodes;
    FullMatrix<double> cell_matrix(n_dofs, n_dofs);
    Vector<double> cell_rhs(n_dofs);
    std::vector<types::global_dof_index> dof_indices(n_dofs);

    scratch.source_new.assign(n_classes, 0.0);
    scratch.source_old.assign(n_classes, 0.0);
    for (std::vector<double> *values : {&scratch.phi, &scratch.streamline, &scratch.laplacian_phi,
                                        &scratch.e_grad_phi, &scratch.grad_D_grad_phi})
      values->resize(n_nodes);
    scratch.grad_phi.resize(n_nodes);
    // The Jacobian's parts that multiply phi_b and e . grad phi_b (b a node,
    // l a class) in row (a, k); see assemble_point.
    for (std::vector<double> *values :
         {&scratch.e_grad_c, &scratch.e_grad_g, &scratch.with_phi, &scratch.with_e_grad_phi,
          &scratch.with_d, &scratch.diagonal_phi, &scratch.diagonal_e_grad_phi})
      values->resize(n_classes);

    system_matrix = 0;
    system_rhs = 0;
    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        if (!cell->is_locally_owned())
          continue;
        fe_values.reinit(cell);
        const FlowAtPoint *flow_at = flow_in(cell);
        next.evaluate(fe_values, cell, iterate, false);
        now.evaluate(fe_values, cell, solution, crank_nicolson && second_derivatives);
        if (bdf2)
          before.evaluate(fe_values, cell, old_solution, false);
        const double h = cell_width<dim>(cell, fe.degree);
        const double nu = artificial_viscosity(cell->active_cell_index());

        cell_matrix = 0;
        cell_rhs = 0;
        for (unsigned int q = 0; q < n_q; ++q)
          assemble_point(fe_values, q, flow_at[q], next, now, before, h, nu, scratch, cell_matrix,
                         cell_rhs);
        cell->get_dof_indices(dof_indices);
        constraints.distribute_local_to_global(cell_matrix, cell_rhs, dof_indices, system_matrix,
                                               system_rhs);
      }
    system_matrix.compress(VectorOperation::add);
    system_rhs.compress(VectorOperation::add);
  }

  /// What the assembly of a step carries from point to point: the step's
  /// constants, the shape functions at the point, the Jacobian's parts of
  /// the node in hand, and the model's state from c^{n+1} and c^n.
  template <int dim>
  struct SegregationProblem<dim>::AssemblyScratch
  {
    bool supg, crank_nicolson, bdf2, second_derivatives;
    double dt, a0, theta;
    std::vector<double> source_new, source_old;
    std::vector<double> phi, streamline, laplacian_phi, e_grad_phi, grad_D_grad_phi;
    std::vector<Tensor<1, dim>> grad_phi;
    std::vector<double> e_grad_c, e_grad_g;
    std::vector<double> with_phi, with_e_grad_phi, with_d, diagonal_phi, diagonal_e_grad_phi;
    PointState state, old_state;
  };

  /// Quadrature point @p q's share of the cell's matrix and right-hand side
  /// (assemble_system has the equations).
  template <int dim>
  void SegregationProblem<dim>::assemble_point(
      const FEValues<dim> &fe_values, unsigned int q, const FlowAtPoint &flow,
      const CellConcentrations &next, const CellConcentrations &now,
      const CellConcentrations &before, double h, double nu, AssemblyScratch &scratch,
      FullMatrix<double> &cell_matrix, Vector<double> &cell_rhs)
  {
    const unsigned int n_classes = parameters.n_classes(), n_nodes = next.n_nodes;
    const auto &dof_of = next.dof_of;
    const double A = parameters.diffusion_coefficient;
    const std::vector<double> &d = parameters.diameters;
    const bool supg = scratch.supg, crank_nicolson = scratch.crank_nicolson, bdf2 = scratch.bdf2,
               second_derivatives = scratch.second_derivatives;
    const double dt = scratch.dt, a0 = scratch.a0, theta = scratch.theta;
    std::vector<double> &source_new = scratch.source_new, &source_old = scratch.source_old;
    std::vector<double> &phi = scratch.phi, &streamline = scratch.streamline,
                        &laplacian_phi = scratch.laplacian_phi, &e_grad_phi = scratch.e_grad_phi,
                        &grad_D_grad_phi = scratch.grad_D_grad_phi, &e_grad_c = scratch.e_grad_c,
                        &e_grad_g = scratch.e_grad_g;
    std::vector<Tensor<1, dim>> &grad_phi = scratch.grad_phi;
    std::vector<double> &with_phi = scratch.with_phi, &with_e_grad_phi = scratch.with_e_grad_phi,
                        &with_d = scratch.with_d, &diagonal_phi = scratch.diagonal_phi,
                        &diagonal_e_grad_phi = scratch.diagonal_e_grad_phi;
    PointState &state = scratch.state, &old_state = scratch.old_state;

    const std::vector<double> &c = next.values[q], &c_old = now.values[q];
    evaluate_state(c, next.gradients[q], flow, state);
    evaluate_state(c_old, now.gradients[q], flow, old_state);
    if (source)
      {
        const Point<dim> &x = fe_values.quadrature_point(q);
        source->set_time(current_time + dt);
        for (unsigned int k = 0; k < n_classes; ++k)
          source_new[k] = source->value(x, k);
        source->set_time(current_time);
        for (unsigned int k = 0; k < n_classes; ++k)
          source_old[k] = source->value(x, k);
      }

    const Tensor<1, dim> &u = flow.velocity, &e = flow.direction;
    const double gamma = flow.shear_rate;
    const double D = state.diffusivity;
    // tau and the SUPG residual's D from c^n, the same in every Newton
    // iteration of the step (their change is of order dt tau).
    const double tau = supg ? supg_parameter(u.norm(), old_state.diffusivity, h) : 0.0;
    if (old_state.diffusivity > 0)
      {
        const double peclet = u.norm() * h / (2 * old_state.diffusivity);
        largest_peclet = std::max(largest_peclet, peclet);
        if (gamma >= 0.1 * largest_shear_rate)
          largest_layer_peclet = std::max(largest_layer_peclet, peclet);
      }
    const double JxW = fe_values.JxW(q);
    const double e_grad_gamma = e * flow.shear_rate_gradient;
    for (unsigned int k = 0; k < n_classes; ++k)
      {
        e_grad_c[k] = e * next.gradients[q][k];
        e_grad_g[k] = e * state.g_gradient[k];
      }
    for (unsigned int a = 0; a < n_nodes; ++a)
      {
        phi[a] = fe_values.shape_value(a, q);
        grad_phi[a] = fe_values.shape_grad(a, q);
        streamline[a] = u * grad_phi[a];
        e_grad_phi[a] = e * grad_phi[a];
        grad_D_grad_phi[a] = old_state.diffusivity_gradient * grad_phi[a];
        laplacian_phi[a] = second_derivatives ? trace(fe_values.shape_hessian(a, q)) : 0.0;
      }
    for (unsigned int a = 0; a < n_nodes; ++a)
      {
        const double test = phi[a] + tau * streamline[a];
        // The Jacobians of -F_k . grad v + tau u . grad v div F_k and
        // of D with respect to c_l, applied to the shape function of
        // node b, are phi_b (s_kl with_phi_k + d_l with_d_k)
        // + e . grad phi_b s_kl with_e_grad_phi_k, and on the
        // diagonal k = l also phi_b diagonal_phi_k
        // + e . grad phi_b diagonal_e_grad_phi_k.
        for (unsigned int k = 0; k < n_classes; ++k)
          {
            const double c_k = c[k], g_k = state.g[k];
            with_phi[k] = -gamma * c_k * e_grad_phi[a] +
                          tau * streamline[a] * (c_k * e_grad_gamma + gamma * e_grad_c[k]);
            with_e_grad_phi[k] = tau * streamline[a] * gamma * c_k;
            // d D / d c_l = 2 A gammadot dbar d_l.
            with_d[k] = 2 * A * gamma * state.mean_diameter * (next.gradients[q][k] * grad_phi[a]);
            diagonal_phi[k] = -gamma * g_k * e_grad_phi[a] +
                              tau * streamline[a] * (g_k * e_grad_gamma + gamma * e_grad_g[k]);
            diagonal_e_grad_phi[k] = tau * streamline[a] * gamma * g_k;
          }
        for (unsigned int b = 0; b < n_nodes; ++b)
          {
            // The part common to all classes: time derivative,
            // advection, diffusion and SUPG of both.
            const double common =
                a0 * phi[b] * test / theta - phi[b] * streamline[a] +
                (D + nu) * (grad_phi[b] * grad_phi[a]) +
                tau * streamline[a] *
                    (streamline[b] - old_state.diffusivity * laplacian_phi[b] - grad_D_grad_phi[b]);
            for (unsigned int k = 0; k < n_classes; ++k)
              {
                const unsigned int i = dof_of[a][k];
                for (unsigned int l = 0; l < n_classes; ++l)
                  {
                    const double s_kl = segregation_matrix[k][l];
                    double entry = phi[b] * (s_kl * with_phi[k] + d[l] * with_d[k]) +
                                   e_grad_phi[b] * s_kl * with_e_grad_phi[k];
                    if (k == l)
                      entry += common + phi[b] * diagonal_phi[k] +
                               e_grad_phi[b] * diagonal_e_grad_phi[k];
                    cell_matrix(i, dof_of[b][l]) += theta * entry * JxW;
                  }
              }
          }
        for (unsigned int k = 0; k < n_classes; ++k)
          {
            const double history =
                bdf2 ? (2 * c_old[k] - 0.5 * before.values[q][k]) / dt : c_old[k] / dt;
            double rhs =
                test * history + theta * (-state.flux[k] * grad_phi[a] +
                                          tau * streamline[a] * state.flux_divergence[k] +
                                          with_d[k] * state.mean_diameter + test * source_new[k]);
            if (crank_nicolson)
              {
                const Tensor<1, dim> &grad_c_old = now.gradients[q][k];
                rhs += 0.5 *
                       (c_old[k] * streamline[a] -
                        (old_state.diffusivity + nu) * (grad_c_old * grad_phi[a]) -
                        tau * streamline[a] *
                            (u * grad_c_old - old_state.diffusivity * now.laplacians[q][k] -
                             old_state.diffusivity_gradient * grad_c_old) +
                        old_state.flux[k] * grad_phi[a] -
                        tau * streamline[a] * old_state.flux_divergence[k] + test * source_old[k]);
              }
            cell_rhs(dof_of[a][k]) += rhs * JxW;
          }
      }
  }

  /// The residual viscosity (Nazarov and Hoffman 2013; the entropy
  /// viscosity of Guermond et al. with the concentration's range, 1, as the
  /// normalisation): in each cell,
  /// @f[ \nu_K = \min\big(\beta h_K \max_K |b|,\;
  ///       c_R h_K^2 \max_{K,k} |R_k|\big), \quad
  ///     R_k = \frac{c_k^n - c_k^{n-1}}{\Delta t} + u\cdot\nabla c_k^n
  ///       + \nabla\cdot F_k - \nabla\cdot(D\nabla c_k^n) - s_k, @f]
  /// b the fastest of the classes' velocities u + gammadot g_k e, h_K the
  /// cell's width over the degree. R is of the order of the truncation error
  /// where c is smooth, so nu does not lower the order of convergence, and
  /// of order 1/h at fronts, where nu is first-order upwinding.
  template <int dim>
  void SegregationProblem<dim>::compute_artificial_viscosity()
  {
    artificial_viscosity = 0;
    if (!parameters.discontinuity_capturing)
      return;
    const unsigned int n_classes = parameters.n_classes();
    const QGauss<dim> quadrature = cell_quadrature();
    const bool second_derivatives = fe.degree > 1;
    FEValues<dim> fe_values(mapping, fe.base_element(0), quadrature,
                            update_values | update_gradients | update_quadrature_points |
                                (second_derivatives ? update_hessians : update_default));
    const unsigned int n_q = quadrature.size();
    CellConcentrations now(fe, n_q), before(fe, n_q);
    PointState state;
    const double dt = parameters.time_step;
    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        if (!cell->is_locally_owned())
          continue;
        fe_values.reinit(cell);
        const FlowAtPoint *flow_at = flow_in(cell);
        now.evaluate(fe_values, cell, solution, second_derivatives);
        before.evaluate(fe_values, cell, old_solution, false);
        if (source)
          source->set_time(current_time);
        double speed = 0, residual = 0;
        for (unsigned int q = 0; q < n_q; ++q)
          {
            const FlowAtPoint &flow = flow_at[q];
            const std::vector<double> &c = now.values[q];
            const std::vector<Tensor<1, dim>> &grad_c = now.gradients[q];
            evaluate_state(c, grad_c, flow, state);
            for (unsigned int k = 0; k < n_classes; ++k)
              {
                speed = std::max(
                    speed, (flow.velocity + flow.shear_rate * state.g[k] * flow.direction).norm());
                const double r = (c[k] - before.values[q][k]) / dt + flow.velocity * grad_c[k] +
                                 state.flux_divergence[k] -
                                 state.diffusivity * now.laplacians[q][k] -
                                 state.diffusivity_gradient * grad_c[k] -
                                 (source ? source->value(fe_values.quadrature_point(q), k) : 0.0);
                residual = std::max(residual, std::abs(r));
              }
          }
        const double h = cell_width<dim>(cell, fe.degree);
        artificial_viscosity(cell->active_cell_index()) =
            std::min(parameters.maximum_viscosity_coefficient * h * speed,
                     parameters.residual_viscosity_coefficient * h * h * residual);
      }
  }

  /// GMRES with block-Jacobi ILU(0) (one block per rank), started from the
  /// Newton iterate, whose residual is the nonlinear one. Preconditioned on
  /// the right, so that the residual GMRES minimises and tests is the true
  /// one, b - A x, in the units of the tolerance below; on the left it would
  /// be the preconditioned residual, in the units of c, which the tolerance
  /// (in those of A, which scale with the cell's measure) would hold far
  /// too tight in 3-D (110 iterations per Newton step instead of 15).
  /// (ILU(1) and (2) take fewer iterations but more time; a Cuthill-McKee
  /// numbering does not help: docs/performance.md.)
  template <int dim>
  double SegregationProblem<dim>::solve_linear_system(bool linear)
  {
    PETScWrappers::MPI::Vector next(locally_owned_dofs, communicator), previous = next,
                                                                       residual = next;
    previous = iterate;
    next = previous;
    // The residual cannot fall much below rounding, eps ||A|| ||x||.
    const double rounding = 1e3 * std::numeric_limits<double>::epsilon() *
                            system_matrix.linfty_norm() * previous.l2_norm();
    const double forcing = linear ? 0.0
                                  : parameters.newton_forcing_term *
                                        system_matrix.residual(residual, next, system_rhs);
    SolverControl control(
        2000, std::max({parameters.linear_tolerance * system_rhs.l2_norm(), rounding, forcing}));
    PETScWrappers::PreconditionBlockJacobi preconditioner(system_matrix);
    PETScWrappers::SolverGMRES solver(control, communicator,
                                      PETScWrappers::SolverGMRES::AdditionalData(100, true));
    try
      {
        solver.solve(system_matrix, next, system_rhs, preconditioner);
      }
    catch (const SolverControl::NoConvergence &failure)
      {
        // A failure of the method (Galerkin's oscillations at high cell
        // Peclet numbers end here), reported as such, not as a crash.
        std::ostringstream message;
        message << "GMRES of the step at t = " << current_time << " s stopped at "
                << failure.last_step << " iterations with a residual of " << failure.last_residual
                << ", above its tolerance " << control.tolerance()
                << "; reduce Continuum/Time step, or use Continuum/Stabilisation = supg with "
                   "Continuum/Discontinuity capturing";
        throw ConvergenceFailure(message.str());
      }
    constraints.distribute(next);
    total_linear_iterations += control.last_step();
    previous -= next;
    iterate = next;
    return previous.linfty_norm();
  }

  /// Newton iterations from the extrapolation 2 c^n - c^{n-1} until no nodal
  /// value changes by more than the tolerance; a model without dependence on
  /// c (S = 0, A = 0) is linear and takes one solve.
  template <int dim>
  unsigned int SegregationProblem<dim>::solve_time_step()
  {
    PETScWrappers::MPI::Vector predictor(locally_owned_dofs, communicator), old = predictor;
    predictor = solution;
    if (timestep_number > 0)
      {
        old = old_solution;
        predictor.sadd(2.0, -1.0, old);
      }
    iterate = predictor;
    compute_artificial_viscosity();
    const bool linear = parameters.segregation_length == 0 && parameters.diffusion_coefficient == 0;
    double change = 0;
    unsigned int iterations = 0;
    do
      {
        assemble_system();
        change = solve_linear_system(linear);
        ++iterations;
      }
    while (!linear && change > parameters.nonlinear_tolerance &&
           iterations < parameters.max_nonlinear_iterations);
    total_nonlinear_iterations += iterations;
    if (!linear && change > parameters.nonlinear_tolerance)
      {
        std::ostringstream message;
        message << "the Newton iterations of the step at t = " << current_time << " s stopped at "
                << iterations << " (Continuum/Maximum nonlinear iterations) with a change of "
                << change
                << " above Continuum/Nonlinear tolerance = " << parameters.nonlinear_tolerance
                << "; reduce Continuum/Time step";
        throw ConvergenceFailure(message.str());
      }
    old_solution = solution;
    solution = iterate;
    current_time += parameters.time_step;
    ++timestep_number;
    return iterations;
  }

  template <int dim>
  void SegregationProblem<dim>::output_results(const std::filesystem::path &directory)
  {
    DataOut<dim> data_out;
    data_out.attach_dof_handler(dof_handler);
    std::vector<std::string> names;
    for (unsigned int k = 0; k < parameters.n_classes(); ++k)
      names.push_back("c_" + std::to_string(k));
    data_out.add_data_vector(solution, names);
    const MeanDiameter<dim> mean_diameter(parameters.diameters);
    data_out.add_data_vector(solution, mean_diameter);
    data_out.build_patches(mapping, fe.degree, DataOut<dim>::curved_inner_cells);

    std::filesystem::create_directories(directory);
    const std::string record = data_out.write_vtu_with_pvtu_record(
        directory.string() + "/", "concentrations", output_records.size(), communicator, 4);
    output_records.emplace_back(current_time, record);
    if (Utilities::MPI::this_mpi_process(communicator) == 0)
      {
        const std::filesystem::path pvd = directory / "concentrations.pvd";
        const std::filesystem::path partial = directory / "concentrations.pvd.partial";
        {
          std::ofstream out(partial);
          DataOutBase::write_pvd_record(out, output_records);
        }
        std::filesystem::rename(partial, pvd);
      }
  }

  template <int dim>
  void SegregationProblem<dim>::run(double end_time, double output_interval,
                                    const std::filesystem::path &directory)
  {
    const bool write = !directory.empty();
    if (write)
      output_results(directory);
    const double dt = parameters.time_step;
    double next_output = current_time + output_interval;
    while (current_time < end_time - 1e-9 * dt)
      {
        solve_time_step();
        if (write && current_time >= next_output - 1e-9 * dt)
          {
            output_results(directory);
            next_output += output_interval;
          }
      }
  }

  template <int dim>
  std::vector<double>
  SegregationProblem<dim>::integrate(const std::function<double(const Point<dim> &)> &weight) const
  {
    const QGauss<dim> quadrature(fe.degree + 2);
    FEValues<dim> fe_values(mapping, fe, quadrature,
                            update_values | update_quadrature_points | update_JxW_values);
    const unsigned int n = parameters.n_classes();
    std::vector<double> totals(n, 0.0);
    std::vector<Vector<double>> values(quadrature.size(), Vector<double>(n));
    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        if (!cell->is_locally_owned())
          continue;
        fe_values.reinit(cell);
        fe_values.get_function_values(solution, values);
        for (unsigned int q = 0; q < quadrature.size(); ++q)
          {
            const double w = weight(fe_values.quadrature_point(q)) * fe_values.JxW(q);
            for (unsigned int k = 0; k < n; ++k)
              totals[k] += w * values[q](k);
          }
      }
    Utilities::MPI::sum(ArrayView<const double>(totals), communicator, ArrayView<double>(totals));
    return totals;
  }

  template <int dim>
  double SegregationProblem<dim>::l2_error(unsigned int k, const Function<dim> &exact) const
  {
    return error_norm(k, exact, VectorTools::L2_norm);
  }

  template <int dim>
  double SegregationProblem<dim>::max_error(unsigned int k, const Function<dim> &exact) const
  {
    return error_norm(k, exact, VectorTools::Linfty_norm);
  }

  template <int dim>
  double SegregationProblem<dim>::error_norm(unsigned int k, const Function<dim> &exact,
                                             VectorTools::NormType norm) const
  {
    const unsigned int n = parameters.n_classes();
    Vector<float> cellwise(triangulation.n_active_cells());
    const ComponentSelectFunction<dim> only_k(k, n);
    VectorTools::integrate_difference(mapping, dof_handler, solution, PerClass<dim>(exact, n, k),
                                      cellwise, QGauss<dim>(fe.degree + 3), norm, &only_k);
    return VectorTools::compute_global_error(triangulation, cellwise, norm);
  }

  template <int dim>
  double SegregationProblem<dim>::sum_defect() const
  {
    const unsigned int n = parameters.n_classes(), n_nodes = fe.base_element(0).n_dofs_per_cell();
    Vector<double> local(fe.n_dofs_per_cell());
    double worst = 0;
    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        if (!cell->is_locally_owned())
          continue;
        cell->get_dof_values(solution, local);
        for (unsigned int node = 0; node < n_nodes; ++node)
          {
            double sum = 0;
            for (unsigned int k = 0; k < n; ++k)
              sum += local(fe.component_to_system_index(k, node));
            worst = std::max(worst, std::abs(sum - 1));
          }
      }
    return Utilities::MPI::max(worst, communicator);
  }

  template <int dim>
  double SegregationProblem<dim>::largest_cell_peclet_number() const
  {
    return Utilities::MPI::max(largest_peclet, communicator);
  }

  template <int dim>
  double SegregationProblem<dim>::largest_cell_peclet_number_in_the_layer() const
  {
    return Utilities::MPI::max(largest_layer_peclet, communicator);
  }

  template <int dim>
  std::pair<double, double> SegregationProblem<dim>::concentration_range() const
  {
    PETScWrappers::MPI::Vector owned(locally_owned_dofs, communicator);
    owned = solution;
    return {owned.min(), owned.max()};
  }

  template class SegregationProblem<2>;
  template class SegregationProblem<3>;
} // namespace continuum
