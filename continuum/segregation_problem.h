#pragma once

#include <base/enum_names.h>

#include <deal.II/base/function.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/tensor.h>
#include <deal.II/distributed/shared_tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/mapping_q.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/petsc_sparse_matrix.h>
#include <deal.II/lac/petsc_vector.h>
#include <deal.II/lac/vector.h>
#include <deal.II/numerics/vector_tools_common.h>

#include <filesystem>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace continuum
{
  /// Plain Galerkin, or streamline-upwind Petrov-Galerkin along the mixture
  /// velocity (Brooks and Hughes 1982; deal.II step-63).
  enum class Stabilisation
  {
    galerkin,
    supg
  };
  inline constexpr base::EnumNames<Stabilisation, 2> stabilisation_names{
      {{Stabilisation::galerkin, "galerkin"}, {Stabilisation::supg, "supg"}}};

  enum class TimeScheme
  {
    crank_nicolson,
    bdf2 ///< the first step by backward Euler
  };
  inline constexpr base::EnumNames<TimeScheme, 2> time_scheme_names{
      {{TimeScheme::crank_nicolson, "crank-nicolson"}, {TimeScheme::bdf2, "bdf2"}}};

  /// The segregation velocity's closure (docs/continuum.md, "Equations").
  enum class SegregationClosure
  {
    polydisperse, ///< w_k = S gammadot ln(d_k / dbar), Schlick et al. 2016
    bidisperse,   ///< w_l = S gammadot (1 - c_l), two classes, the larger last
    /// w_k = S gammadot (p_k - sum_j c_j p_j): ln d_k of the polydisperse
    /// closure replaced by a profile p_k fitted class by class
    per_class
  };
  inline constexpr base::EnumNames<SegregationClosure, 3> closure_names{
      {{SegregationClosure::polydisperse, "polydisperse"},
       {SegregationClosure::bidisperse, "bidisperse"},
       {SegregationClosure::per_class, "per class"}}};

  /// The parameters of the advection-segregation-diffusion model and of its
  /// discretisation; validate() names the key, the bad value and the range.
  struct SegregationParameters
  {
    std::vector<double> diameters; ///< d_k of each size class [m]
    SegregationClosure closure = SegregationClosure::polydisperse;
    /// p_k of the per-class closure, one per class, in any units: it is
    /// rescaled so that p_last - p_first = ln(d_last / d_first), so that S
    /// keeps its polydisperse meaning between the extreme classes.
    std::vector<double> class_profile;
    double segregation_length = 0;        ///< S [m]
    double diffusion_coefficient = 0.042; ///< A in D = A gammadot dbar^2 [-]
    double minimum_diffusivity = 1e-9;    ///< D_min, added where gammadot vanishes [m^2/s]
    unsigned int degree = 1;              ///< of the Lagrange elements
    Stabilisation stabilisation = Stabilisation::supg;
    /// Adds to D, in each cell and for all classes alike, the artificial
    /// diffusivity nu = min(beta h |b|, c_R h^2 |R|) from the residual R of
    /// the last step (residual viscosity, as the entropy viscosity of step-31).
    bool discontinuity_capturing = true;
    double maximum_viscosity_coefficient = 0.25; ///< beta [-]
    double residual_viscosity_coefficient = 8.0; ///< c_R [-]
    TimeScheme time_scheme = TimeScheme::bdf2;
    double time_step = 1e-2; ///< [s]
    /// Newton iterations stop when no nodal value changes by more than this.
    double nonlinear_tolerance = 1e-8;
    unsigned int max_nonlinear_iterations = 50;
    /// GMRES stops at this residual relative to the right-hand side's norm,
    /// or at the Newton forcing term below, whichever is larger.
    double linear_tolerance = 1e-12;
    /// A Newton iteration's GMRES stops once its residual is this fraction
    /// of the one it starts from, the nonlinear residual of the iterate
    /// (inexact Newton: the final iterations converge linearly at this
    /// rate, not quadratically, for fewer GMRES iterations). A model that
    /// is linear in c is solved to the linear tolerance in one step.
    double newton_forcing_term = 1e-6;

    unsigned int n_classes() const { return diameters.size(); }
    /// Throws std::invalid_argument naming the bad parameter.
    void validate() const;
  };

  /// The flow a segregation problem is solved in, given as functions of
  /// position, interpolated once onto the mesh.
  template <int dim>
  struct Kinematics
  {
    /// psi [m^2/s]: the mixture velocity is u = e_y x grad psi, in 2-D
    /// (d psi/dz, -d psi/dx) in the x-z cross-section, in 3-D the same with no
    /// velocity along the drum's axis y. Divergence-free, and with psi = 0 on
    /// the boundary nothing crosses it: sum_k c_k = 1 is kept exactly.
    const dealii::Function<dim> *stream_function = nullptr;
    /// gammadot [1/s] (negative values are taken as zero).
    const dealii::Function<dim> *shear_rate = nullptr;
    /// The direction e of segregation, where no pressure is given: the free
    /// surface's normal out of the bed.
    dealii::Tensor<1, dim> surface_normal;
    /// p [Pa]; when given, e = (-grad p + g_0 n) / |-grad p + g_0 n|: down
    /// the pressure gradient, and along n where |grad p| << g_0.
    const dealii::Function<dim> *pressure = nullptr;
    double pressure_gradient_scale = 0; ///< g_0 [Pa/m]
  };

  /// The implicit step's Newton iterations, or a linear solve within them,
  /// did not reach their tolerance.
  class ConvergenceFailure : public std::runtime_error
  {
  public:
    using std::runtime_error::runtime_error;
  };

  /// The advection-segregation-diffusion model of docs/continuum.md for
  /// N size classes with volume concentrations c_k, sum_k c_k = 1:
  /// @f[
  ///   \partial_t c_k + \nabla\cdot(u c_k) + \nabla\cdot F_k
  ///     = \nabla\cdot(D \nabla c_k) + s_k,
  ///   \qquad F_k = \dot\gamma\, c_k \sum_j s_{kj} c_j\, e,
  /// @f]
  /// with no flux, (u c_k + F_k - D grad c_k) . n = 0, on every boundary. The
  /// segregation flux is written with the antisymmetric matrix s_kj:
  /// s_kj = S ln(d_k / d_j) for the polydisperse closure, which for sum c = 1
  /// is c_k w_k with w_k = S gammadot (ln(d_k/dbar) - sum_j c_j ln(d_j/dbar)),
  /// the closure corrected so that sum_k c_k w_k = 0; s_kj = S (p_k - p_j)
  /// for the per-class one, the same with a fitted profile p_k for ln d_k;
  /// and s_ls = -s_sl = S for the bidisperse one, F_l = S gammadot c_l (1 -
  /// c_l) e. The antisymmetry
  /// makes sum_k F_k = 0 for any c, so the fluxes cannot change sum_k c_k.
  /// D = A gammadot dbar^2 + D_min, dbar = sum_j c_j d_j.
  ///
  /// Continuous Lagrange elements of a chosen degree, one component per
  /// class, on a mesh shared by all MPI ranks
  /// (parallel::shared::Triangulation), PETSc matrices and vectors, GMRES
  /// with block-Jacobi ILU(0). In time, Crank-Nicolson or BDF2, implicit in
  /// every term. F is bilinear in c and is linearised by Newton's method,
  /// coupling the classes, as is D through dbar. Since the linearised fluxes
  /// also sum to zero over k, every iterate keeps sum_k c_k = 1. A residual
  /// viscosity, the same for all classes, captures the fronts the mesh does
  /// not resolve (docs/continuum.md has the weak form and the measured
  /// convergence).
  template <int dim>
  class SegregationProblem
  {
  public:
    /// @p make_mesh builds the mesh; it is called twice, for the shared
    /// triangulation and for a serial copy that holds the kinematic fields.
    SegregationProblem(const SegregationParameters &parameters,
                       const std::function<void(dealii::Triangulation<dim> &)> &make_mesh,
                       MPI_Comm communicator = MPI_COMM_WORLD);

    void set_kinematics(const Kinematics<dim> &kinematics);
    /// c_k(x, 0) = @p initial.value(x, k).
    void set_initial_concentrations(const dealii::Function<dim> &initial);
    /// A source s_k(x, t) = @p source.value(x, k) at @p source's time (for
    /// manufactured solutions).
    void set_source(dealii::Function<dim> &source);
    /// c_k = @p values[k] on the boundary @p boundary instead of no flux.
    void fix_concentrations(dealii::types::boundary_id boundary, std::vector<double> values);

    /// One step of the time scheme; returns the Newton iterations it took.
    /// Throws ConvergenceFailure when they do not reach the tolerance.
    unsigned int solve_time_step();
    /// Writes the concentrations and dbar as VTU/PVTU, numbered, and the
    /// PVD record of every output so far (ParaView opens it).
    void output_results(const std::filesystem::path &directory);
    /// Steps until @p end_time, writing output every @p output_interval [s]
    /// into @p directory (none if empty).
    void run(double end_time, double output_interval, const std::filesystem::path &directory);

    double time() const { return current_time; }
    unsigned int n_dofs_per_class() const { return dof_handler.n_dofs() / parameters.n_classes(); }
    unsigned int n_cells() const { return triangulation.n_global_active_cells(); }
    /// The integrals of weight(x) c_k(x) over the bed, for each class.
    std::vector<double>
    integrate(const std::function<double(const dealii::Point<dim> &)> &weight) const;
    /// The L2 norm of c_k - exact.value(x, k) over the bed.
    double l2_error(unsigned int k, const dealii::Function<dim> &exact) const;
    /// The largest |c_k - exact.value(x, k)| at the quadrature points of l2_error.
    double max_error(unsigned int k, const dealii::Function<dim> &exact) const;
    /// max over the nodes of |sum_k c_k - 1|.
    double sum_defect() const;
    /// The smallest and largest nodal concentration of any class.
    std::pair<double, double> concentration_range() const;
    /// The nodal values of every c_k (interleaved by node).
    const dealii::PETScWrappers::MPI::Vector &concentrations() const { return solution; }
    /// Their degrees of freedom and the bed's mapping, to evaluate them.
    const dealii::DoFHandler<dim> &dofs() const { return dof_handler; }
    const dealii::Mapping<dim> &mapping_of_the_bed() const { return mapping; }
    /// The largest cell Peclet number |u| h / (2 D) met at a quadrature
    /// point so far (h the cell's width over the degree, D without the
    /// artificial viscosity): above 1 plain Galerkin oscillates.
    double largest_cell_peclet_number() const;
    /// The same where the shear rate is at least a tenth of its largest: in
    /// the flowing layer, where the concentrations have their fronts (below
    /// it the bed turns as a solid body, its Peclet number set by D_min).
    double largest_cell_peclet_number_in_the_layer() const;
    /// Totals of Newton and GMRES iterations so far.
    unsigned int n_nonlinear_iterations() const { return total_nonlinear_iterations; }
    unsigned int n_linear_iterations() const { return total_linear_iterations; }

  private:
    /// The norm @p norm of c_k - exact.value(x, k) over the bed.
    double error_norm(unsigned int k, const dealii::Function<dim> &exact,
                      dealii::VectorTools::NormType norm) const;
    /// The flow at a quadrature point.
    struct FlowAtPoint
    {
      dealii::Tensor<1, dim> velocity, shear_rate_gradient, direction;
      double shear_rate;
    };
    /// c_k, grad c_k and Laplacian c_k at the quadrature points of a cell.
    struct CellConcentrations;
    /// The model's coefficients at a quadrature point, from the
    /// concentrations there.
    struct PointState
    {
      double mean_diameter; ///< dbar
      double diffusivity;
      dealii::Tensor<1, dim> diffusivity_gradient;
      std::vector<double> g; ///< sum_j s_kj c_j [m]
      std::vector<dealii::Tensor<1, dim>> g_gradient;
      std::vector<dealii::Tensor<1, dim>> flux; ///< F_k
      std::vector<double> flux_divergence;      ///< div F_k, but for div e
    };

    void setup_system();
    void setup_constraints();
    /// The flow at the quadrature points of every locally owned cell, from
    /// the kinematic fields: tabulated once, as they do not change in time.
    void tabulate_flow();
    /// The flow at the first quadrature point of @p cell (the others follow).
    const FlowAtPoint *
    flow_in(const typename dealii::DoFHandler<dim>::active_cell_iterator &cell) const;
    /// The quadrature of the assembly, QGauss(degree + 1).
    dealii::QGauss<dim> cell_quadrature() const;
    /// nu in each cell from c^n and c^{n-1}: lagged, so that it is the same
    /// in every Newton iteration of a step.
    void compute_artificial_viscosity();
    /// The linearised system about the Newton iterate.
    void assemble_system();
    struct AssemblyScratch;
    void assemble_point(const dealii::FEValues<dim, dim> &fe_values, unsigned int q,
                        const FlowAtPoint &flow, const CellConcentrations &next,
                        const CellConcentrations &now, const CellConcentrations &before, double h,
                        double nu, AssemblyScratch &scratch,
                        dealii::FullMatrix<double> &cell_matrix, dealii::Vector<double> &cell_rhs);
    /// Solves it for the next iterate (to the Newton forcing term unless the
    /// model is @p linear); returns the largest change of a nodal value.
    double solve_linear_system(bool linear);
    /// D, grad D, g_k, F_k and div F_k from the concentrations @p c and
    /// their gradients at a point.
    void evaluate_state(const std::vector<double> &c,
                        const std::vector<dealii::Tensor<1, dim>> &c_gradients,
                        const FlowAtPoint &flow, PointState &state) const;

    MPI_Comm communicator;
    SegregationParameters parameters;
    std::vector<std::vector<double>> segregation_matrix; // s_kj [m]

    dealii::parallel::shared::Triangulation<dim> triangulation;
    dealii::Triangulation<dim> kinematics_triangulation;
    dealii::FESystem<dim> fe;
    dealii::MappingQ<dim> mapping;
    dealii::DoFHandler<dim> dof_handler;
    dealii::IndexSet locally_owned_dofs, locally_relevant_dofs;
    dealii::AffineConstraints<double> constraints;
    std::map<dealii::types::boundary_id, std::vector<double>> fixed_concentrations;

    // The flow, on the serial copy of the mesh (every rank holds all of it).
    dealii::FE_Q<dim> stream_fe, field_fe;
    dealii::DoFHandler<dim> stream_dofs, field_dofs;
    dealii::Vector<double> stream_function, shear_rate, pressure;
    dealii::Tensor<1, dim> surface_normal;
    double pressure_gradient_scale = 0;
    std::vector<FlowAtPoint> flow_at_points; // per active cell and quadrature point
    double largest_shear_rate = 0;
    double largest_peclet = 0, largest_layer_peclet = 0; // on this rank's cells
    dealii::Function<dim> *source = nullptr;
    dealii::Vector<double> artificial_viscosity; // per active cell [m^2/s]

    dealii::PETScWrappers::MPI::SparseMatrix system_matrix;
    // c^n, c^{n-1} and the Newton iterate for c^{n+1} (ghosted).
    dealii::PETScWrappers::MPI::Vector solution, old_solution, iterate;
    dealii::PETScWrappers::MPI::Vector system_rhs;

    double current_time = 0;
    unsigned int timestep_number = 0;
    unsigned int total_nonlinear_iterations = 0, total_linear_iterations = 0;
    std::vector<std::pair<double, std::string>> output_records;
  };
} // namespace continuum
