#pragma once

#include <coupling/coarse_graining.h>

#include <deal.II/base/function.h>
#include <deal.II/base/point.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/mapping_q.h>
#include <deal.II/grid/grid_tools_cache.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/sparse_direct.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_pattern.h>
#include <deal.II/lac/vector.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace coupling
{
  /// The bed in the drum's cross-section: the part of the disk of the drum's
  /// radius below its free surface, the line x . n = offset with n the
  /// surface's unit normal pointing out of the bed.
  struct BedRegion
  {
    double radius = 0;                 ///< of the drum [m]
    dealii::Point<2> normal{0.0, 1.0}; ///< (n_x, n_z), out of the bed
    double offset = 0;                 ///< of the surface from the axis along n [m]

    /// beta from the horizontal [deg], as the DEM's observables give it.
    double slope_angle() const;
    /// The area of the circular segment [m^2].
    double area() const;
  };

  /// Boundary ids of the bed mesh.
  enum BedBoundary : dealii::types::boundary_id
  {
    drum_wall = 0,
    free_surface = 1,
    lateral_walls = 2 ///< the end walls y = -L and y = L of the 3-D bed
  };

  /// The bed of a time-averaged cross-section: the free surface is the
  /// line fitted (least squares) to the level where each column's solid
  /// fraction falls to half the bulk value (the 95th percentile of nu) from
  /// below, over the middle @p surface_share of the bed's extent along x.
  /// Throws std::runtime_error when the field holds no bed.
  BedRegion find_bed_region(const CoarseGrainedFields &cross_section, double drum_radius,
                            double surface_share = 0.6);

  /// A quadrilateral mesh of the bed in the x-z plane (deal.II's 2-D x, y
  /// are the lab's x, z): the half disk's mesh, refined @p refinements
  /// times, mapped onto the circular segment so that the half disk's arc
  /// becomes the drum wall (boundary id drum_wall, manifold 0, a
  /// SphericalManifold about the axis) and its flat side the free surface
  /// (free_surface).
  void make_bed_mesh(const BedRegion &bed, unsigned int refinements,
                     dealii::Triangulation<2> &mesh);

  /// The 3-D bed over the drum's length, -L <= y <= L: the 2-D mesh of
  /// make_bed_mesh extruded along y into @p axial_layers layers of cells,
  /// or, with 0, into layers about as thick as the cross-section's cells are
  /// wide; the drum wall (manifold 0, a CylindricalManifold about the y
  /// axis) and the surface keep their ids, the end walls get lateral_walls.
  void make_bed_mesh(const BedRegion &bed, unsigned int refinements, double half_length,
                     unsigned int axial_layers, dealii::Triangulation<3> &mesh);

  /// The layers of cells along the drum of that mesh: @p axial_layers, or
  /// with 0 as many as make the cells about as long as wide.
  unsigned int axial_layers_of(const BedRegion &bed, unsigned int refinements, double half_length,
                               unsigned int axial_layers);

  /// A field of a regular grid, the cross-section's in 2-D (x, z) or the
  /// volume's in 3-D (x, y, z), stored as CoarseGrainedFields stores it
  /// (first grid axis slowest, @p components values per node), interpolated
  /// multilinearly between the nodes, zero outside the grid.
  template <int dim>
  class GridFunction : public dealii::Function<dim>
  {
  public:
    GridFunction(const Grid &grid, std::vector<double> values, unsigned int components = 1);
    double value(const dealii::Point<dim> &p, unsigned int component = 0) const override;

  private:
    Grid grid;
    std::vector<double> values;
    unsigned int stride;
  };

  class SolenoidalProjection;

  /// L2 projection of fields onto continuous Lagrange elements of degree
  /// @p degree on the bed mesh, with a mapping of degree + 1 that follows the
  /// drum's curved wall:
  ///   find u_h in V_h with (u_h, v) = (f, v) for all v in V_h,
  /// the mass matrix assembled and factorised once for all fields.
  template <int dim>
  class BedProjection
  {
  public:
    BedProjection(const dealii::Triangulation<dim> &mesh, unsigned int degree);

    /// The coefficients of the projection of @p field.
    dealii::Vector<double> project(const dealii::Function<dim> &field) const;

    /// The projection of a component of u = curl psi (0: x, 1: z), for the
    /// figures: u itself is discontinuous across cells. 2-D only.
    dealii::Vector<double> project_curl(const SolenoidalProjection &stream,
                                        const dealii::Vector<double> &psi,
                                        unsigned int component) const;

    /// The projection of q_a - d phi / dx_a, the component @p axis of a flux
    /// corrected by the gradient of a potential on @p potential_dofs (a
    /// WeakLerayProjection's) over the same mesh.
    dealii::Vector<double> project_corrected(const dealii::Function<dim> &q_a,
                                             const dealii::DoFHandler<dim> &potential_dofs,
                                             const dealii::Vector<double> &phi,
                                             unsigned int axis) const;

    /// || f - P f ||_L2 over the bed, by Gauss quadrature of degree + 3.
    double l2_error(const dealii::Function<dim> &field,
                    const dealii::Vector<double> &projected) const;

    /// The integral of a projected field over the bed.
    double integral(const dealii::Vector<double> &projected) const;

    /// Writes the named fields as a VTU file (ParaView), atomically, with
    /// cells subdivided to show the elements' degree.
    void write_vtu(const std::filesystem::path &file,
                   const std::map<std::string, dealii::Vector<double>> &fields) const;

    const dealii::DoFHandler<dim> &dofs() const { return dof_handler; }
    const dealii::Mapping<dim> &mapping_of_the_bed() const { return mapping; }
    unsigned int element_degree() const { return degree; }

  private:
    void setup_system();
    void assemble_system();

    /// The projection of value(x, grad v(x)) for v on @p other_dofs, a
    /// DoFHandler of the same mesh.
    template <typename Value>
    dealii::Vector<double> project_with_gradient(const dealii::DoFHandler<dim> &other_dofs,
                                                 const dealii::Vector<double> &other,
                                                 Value &&value) const;

    unsigned int degree;
    dealii::FE_Q<dim> fe;
    dealii::MappingQ<dim> mapping;
    dealii::DoFHandler<dim> dof_handler;
    dealii::SparsityPattern sparsity_pattern;
    dealii::SparseMatrix<double> mass_matrix;
    dealii::SparseDirectUMFPACK mass_solver;
  };
  /// How far a flux field q on the bed is from conserving mass: the L2 norm
  /// of div q over the bed in units of ||q|| / R, and the rms of q . n over
  /// the boundary in units of the rms of |q| there.
  struct FluxDefect
  {
    double divergence = 0;
    double boundary_flux = 0;
  };

  /// The projection of a flux field q onto the fields with no divergence and
  /// no flux through the bed's boundary (the Helmholtz-Leray projection), in
  /// two dimensions by a stream function: u = curl psi = (d psi/dz, -d psi/dx)
  /// with psi = 0 on the whole boundary, and psi in H^1_0 the minimiser of
  /// ||curl psi - q||, i.e.
  ///   (grad psi, grad v) = (q, curl v)   for all v in V_h with v = 0 on the boundary.
  /// u_h = curl psi_h is divergence-free in each cell, its normal component
  /// is continuous across faces and vanishes on the boundary (the tangential
  /// derivative of psi), so it conserves mass exactly on the mesh; q - u_h
  /// is the gradient part that the projection removes.
  class SolenoidalProjection
  {
  public:
    /// psi of degree @p degree + 1, so that u_h has the degree of the fields.
    SolenoidalProjection(const dealii::Triangulation<2> &mesh, unsigned int degree);

    /// The stream function of the projection of q = (q_x, q_z).
    dealii::Vector<double> project(const dealii::Function<2> &q_x,
                                   const dealii::Function<2> &q_z) const;

    /// || curl psi - (q_x, q_z) ||_L2 over the bed.
    double l2_distance(const dealii::Vector<double> &psi, const dealii::Function<2> &q_x,
                       const dealii::Function<2> &q_z) const;

    /// The defect of curl psi (zero to rounding, as the tests check).
    FluxDefect defect(const dealii::Vector<double> &psi) const;

    const dealii::DoFHandler<2> &dofs() const { return dof_handler; }
    const dealii::Mapping<2> &mapping_of_the_bed() const { return mapping; }

  private:
    void setup_system();
    void assemble_system();

    unsigned int degree;
    dealii::FE_Q<2> fe;
    dealii::MappingQ<2> mapping;
    dealii::DoFHandler<2> dof_handler;
    dealii::AffineConstraints<double> constraints;
    dealii::SparsityPattern sparsity_pattern;
    dealii::SparseMatrix<double> stiffness_matrix;
    dealii::SparseDirectUMFPACK solver;
  };

  /// A finite element field on the bed as a Function of the point, for
  /// interpolation onto another mesh. The cell around a point is found with
  /// the vertex search tree of a GridTools::Cache, starting from the last
  /// cell found; deal.II 9.4's FEFieldFunction searches every vertex when a
  /// point leaves its last cell and builds an FEValues for every point, which
  /// made it most of the continuum stage's set-up.
  class FieldFunction : public dealii::Function<2>
  {
  public:
    FieldFunction(const dealii::DoFHandler<2> &dofs, const dealii::Vector<double> &values,
                  const dealii::Mapping<2> &mapping);
    /// Throws std::runtime_error for a point outside the bed.
    double value(const dealii::Point<2> &p, unsigned int component = 0) const override;

  private:
    const dealii::DoFHandler<2> &dofs;
    const dealii::Vector<double> &values;
    dealii::GridTools::Cache<2> cache;
    mutable dealii::Triangulation<2>::active_cell_iterator hint;
    mutable std::vector<dealii::types::global_dof_index> dof_indices;
  };

  /// The Helmholtz-Leray projection in its weak form, for 2-D and 3-D beds:
  /// u = q - grad phi with phi in V_h the solution of the Neumann problem
  ///   (grad phi, grad v) = (q, grad v)   for all v in V_h
  /// (phi fixed at one node; the right-hand side is compatible since
  /// constants give zero). Then (u, grad v) = 0 for every v in V_h: u has no
  /// divergence and no flux through the boundary when tested with V_h, which
  /// is what a Galerkin advection of concentrations in V_h, written in
  /// conservation form -(u c, grad v), needs to keep c = 1 a solution, that
  /// is sum c_k = 1. Pointwise, div u is not zero inside the cells.
  template <int dim>
  class WeakLerayProjection
  {
  public:
    WeakLerayProjection(const dealii::Triangulation<dim> &mesh, unsigned int degree);

    /// phi for the flux q with components @p q (dim of them).
    dealii::Vector<double> potential(const std::vector<const dealii::Function<dim> *> &q) const;

    /// max_i |(q - grad phi, grad v_i)| over max_i |(q, grad v_i)|: 1 for a
    /// zero phi, zero to rounding for the potential of q.
    double weak_divergence(const std::vector<const dealii::Function<dim> *> &q,
                           const dealii::Vector<double> &phi) const;

    const dealii::DoFHandler<dim> &dofs() const { return dof_handler; }

  private:
    /// (q - grad phi, grad v_i) for every i.
    dealii::Vector<double> tested_flux(const std::vector<const dealii::Function<dim> *> &q,
                                       const dealii::Vector<double> *phi) const;

    unsigned int degree;
    dealii::FE_Q<dim> fe;
    dealii::MappingQ<dim> mapping;
    dealii::DoFHandler<dim> dof_handler;
    dealii::AffineConstraints<double> constraints;
    dealii::SparsityPattern sparsity_pattern;
    dealii::SparseMatrix<double> stiffness_matrix;
    dealii::SparseDirectUMFPACK solver;
  };

  /// The defect of a flux field given by its continuous components on the
  /// projection's elements (the L2 projections of nu u_x and nu u_z).
  FluxDefect flux_defect(const BedProjection<2> &projection, const dealii::Vector<double> &q_x,
                         const dealii::Vector<double> &q_z);
} // namespace coupling
