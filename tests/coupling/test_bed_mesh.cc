// The bed's mesh and the projection of fields onto it: the free surface is
// found from a solid-fraction field, the mesh covers the circular segment
// below it with the drum wall curved, and the L2 projection converges at the
// rates of Q1 and Q2 elements (2 and 3) on three refinements.

#include <coupling/bed_mesh.h>

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/grid/grid_tools.h>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <iostream>
#include <map>

namespace
{
  using dealii::Point;

  constexpr double radius = 1e-3;

  coupling::BedRegion tilted_bed(double angle_deg, double offset)
  {
    coupling::BedRegion bed;
    bed.radius = radius;
    const double beta = angle_deg * M_PI / 180;
    bed.normal = Point<2>(std::sin(beta), std::cos(beta));
    bed.offset = offset;
    return bed;
  }

  // A cross-section whose solid fraction is 0.6 in the segment and falls
  // to zero over a kernel's width across its free surface: the fitted
  // surface is the segment's, within 0.05 degrees and 0.05 grid spacings
  // (the half level of a symmetric fall is exact but for the interpolation).
  TEST(BedMesh, FreeSurfaceIsFoundFromTheSolidFraction)
  {
    const coupling::BedRegion truth = tilted_bed(32, -0.25 * radius);
    coupling::CoarseGrainedFields fields;
    fields.grid.coordinates = coupling::Coordinates::cross_section;
    fields.grid.spacing = radius / 50;
    fields.grid.origin = {-1.2 * radius, -1.2 * radius};
    fields.grid.n = {121, 121};
    for (std::size_t i = 0; i < 121; ++i)
      for (std::size_t k = 0; k < 121; ++k)
        {
          const Point<2> x(fields.grid.origin[0] + i * fields.grid.spacing,
                           fields.grid.origin[1] + k * fields.grid.spacing);
          const double above = x * truth.normal - truth.offset;
          const double in_drum = x.norm() < radius ? 1.0 : 0.0;
          fields.volume_fraction.push_back(0.3 * (1 - std::tanh(above / (0.05 * radius))) *
                                           in_drum);
        }
    const coupling::BedRegion found = coupling::find_bed_region(fields, radius);
    std::cout << "angle " << found.slope_angle() << " deg, offset error "
              << (found.offset - truth.offset) / fields.grid.spacing << " spacings\n";
    EXPECT_NEAR(found.slope_angle(), 32.0, 0.05);
    EXPECT_NEAR(found.offset, truth.offset, 0.05 * fields.grid.spacing);
  }

  /// The area and the lengths of the two boundaries, by the projection's
  /// mapping (degree + 1).
  struct Measures
  {
    double area = 0, wall = 0, surface = 0;
  };

  Measures measure(const dealii::Triangulation<2> &mesh, unsigned int degree)
  {
    const dealii::MappingQ<2> mapping(degree + 1);
    const dealii::FE_Q<2> fe(degree);
    const dealii::QGauss<2> cells(degree + 3);
    const dealii::QGauss<1> faces(degree + 3);
    dealii::FEValues<2> cell_values(mapping, fe, cells, dealii::update_JxW_values);
    dealii::FEFaceValues<2> face_values(mapping, fe, faces, dealii::update_JxW_values);
    dealii::DoFHandler<2> dofs(mesh);
    dofs.distribute_dofs(fe);
    Measures result;
    for (const auto &cell : dofs.active_cell_iterators())
      {
        cell_values.reinit(cell);
        for (const unsigned int q : cell_values.quadrature_point_indices())
          result.area += cell_values.JxW(q);
        for (const unsigned int f : cell->face_indices())
          if (cell->face(f)->at_boundary())
            {
              face_values.reinit(cell, f);
              double length = 0;
              for (const unsigned int q : face_values.quadrature_point_indices())
                length += face_values.JxW(q);
              (cell->face(f)->boundary_id() == coupling::drum_wall ? result.wall
                                                                   : result.surface) += length;
            }
      }
    return result;
  }

  // The mesh is the segment: its area and the lengths of its arc and chord
  // against the circle's, to the accuracy of a cubic mapping of the arc
  // (7e-10 and 9e-11 measured at 3 refinements).
  TEST(BedMesh, MeshCoversTheSegmentWithACurvedDrumWall)
  {
    for (const double offset : {-0.4 * radius, 0.1 * radius})
      {
        const coupling::BedRegion bed = tilted_bed(40, offset);
        dealii::Triangulation<2> mesh;
        coupling::make_bed_mesh(bed, 3, mesh);
        EXPECT_EQ(mesh.n_active_cells(), 4u * 64u);
        const Measures found = measure(mesh, 2);
        const double half_angle = std::acos(-offset / radius);
        std::cout << "area " << found.area / bed.area() - 1 << ", wall "
                  << found.wall / (2 * radius * half_angle) - 1 << ", surface "
                  << found.surface / (2 * radius * std::sin(half_angle)) - 1 << "\n";
        EXPECT_NEAR(found.area / bed.area(), 1.0, 1e-8);
        EXPECT_NEAR(found.wall / (2 * radius * half_angle), 1.0, 1e-8);
        EXPECT_NEAR(found.surface / (2 * radius * std::sin(half_angle)), 1.0, 1e-12);
        // No cell is turned inside out by the map onto the segment.
        for (const auto &cell : mesh.active_cell_iterators())
          EXPECT_GT(cell->measure(), 0);
      }
  }

  class SmoothField : public dealii::Function<2>
  {
  public:
    double value(const Point<2> &p, unsigned int = 0) const override
    {
      const double x = p[0] / radius, z = p[1] / radius;
      return std::sin(3 * x) * std::cos(2 * z) + x * z;
    }
  };

  // The L2 projection onto Q_k converges as h^(k+1): on three refinements
  // the measured orders exceed k + 1 - 0.1.
  TEST(BedMesh, ProjectionConvergesAtTheElementsOrder)
  {
    const coupling::BedRegion bed = tilted_bed(35, -0.3 * radius);
    const SmoothField field;
    for (const unsigned int degree : {1u, 2u})
      {
        std::vector<double> errors;
        for (const unsigned int refinements : {3u, 4u, 5u})
          {
            dealii::Triangulation<2> mesh;
            coupling::make_bed_mesh(bed, refinements, mesh);
            const coupling::BedProjection<2> projection(mesh, degree);
            errors.push_back(projection.l2_error(field, projection.project(field)));
          }
        std::cout << "Q" << degree << " L2 errors " << errors[0] << ", " << errors[1] << ", "
                  << errors[2] << "\n";
        for (std::size_t r = 1; r < errors.size(); ++r)
          EXPECT_GT(std::log2(errors[r - 1] / errors[r]), degree + 1 - 0.1)
              << "Q" << degree << ", errors " << errors[r - 1] << " -> " << errors[r];
      }
  }

  // A linear field on the coarse-graining grid is interpolated exactly, and
  // its projection keeps its integral over the bed.
  TEST(BedMesh, GridFieldsAreInterpolatedAndProjected)
  {
    coupling::Grid grid;
    grid.coordinates = coupling::Coordinates::cross_section;
    grid.spacing = radius / 20;
    grid.origin = {-1.1 * radius, -1.1 * radius};
    grid.n = {45, 45};
    std::vector<double> values;
    for (std::size_t i = 0; i < 45; ++i)
      for (std::size_t k = 0; k < 45; ++k)
        values.push_back(0.5 + 0.2 * (grid.origin[0] + i * grid.spacing) / radius -
                         0.1 * (grid.origin[1] + k * grid.spacing) / radius);
    const coupling::GridFunction<2> field(grid, values);
    EXPECT_NEAR(field.value(Point<2>(0.37 * radius, -0.61 * radius)), 0.5 + 0.2 * 0.37 + 0.1 * 0.61,
                1e-12);
    EXPECT_EQ(field.value(Point<2>(2 * radius, 0)), 0.0);

    const coupling::BedRegion bed = tilted_bed(30, -0.2 * radius);
    dealii::Triangulation<2> mesh;
    coupling::make_bed_mesh(bed, 3, mesh);
    const coupling::BedProjection<2> projection(mesh, 1);
    const auto projected = projection.project(field);
    // Constants lie in the space, so the projection keeps the integral: the
    // segment's first moment is -(2/3) (R^2 - d^2)^(3/2) n.
    const double moment = -2.0 / 3 * std::pow(radius * radius - bed.offset * bed.offset, 1.5);
    const double exact =
        0.5 * bed.area() + (0.2 * bed.normal[0] - 0.1 * bed.normal[1]) * moment / radius;
    // To the quadratic mapping's error in the area (1.9e-6 measured).
    EXPECT_NEAR(projection.integral(projected) / exact, 1.0, 5e-6);
    // Linear functions are not quite in Q1 on the cells that the quadratic
    // mapping curves along the wall: the error is that of those cells.
    EXPECT_LT(projection.l2_error(field, projected) / (0.5 * std::sqrt(bed.area())), 1e-4);
  }
  /// q = curl psi_0 + grad g on the bed: psi_0 = U (R^2 - |x|^2)(d - x . n) / R^2
  /// vanishes on the drum wall and on the surface, so curl psi_0 is the
  /// solenoidal, tangential part of q and grad g the rest, with
  /// g = U (x^2 + x z + 2 z^2) / R: div grad g = 6 U / R, and a flux through
  /// the boundary.
  struct HelmholtzField
  {
    coupling::BedRegion bed;
    double speed = 1e-2;

    dealii::Tensor<1, 2> solenoidal(const Point<2> &p) const
    {
      const double A = radius * radius - p.norm_square();
      const double B = bed.offset - p * bed.normal;
      const double scale = speed / (radius * radius);
      return dealii::Tensor<1, 2>({scale * (-2 * p[1] * B - A * bed.normal[1]),
                                   scale * (2 * p[0] * B + A * bed.normal[0])});
    }
    dealii::Tensor<1, 2> total(const Point<2> &p) const
    {
      return solenoidal(p) +
             speed / radius * dealii::Tensor<1, 2>({2 * p[0] + p[1], 4 * p[1] + p[0]});
    }
  };

  class Component : public dealii::Function<2>
  {
  public:
    Component(std::function<dealii::Tensor<1, 2>(const Point<2> &)> field, unsigned int axis)
        : field(std::move(field))
        , axis(axis)
    {
    }
    double value(const Point<2> &p, unsigned int = 0) const override { return field(p)[axis]; }

  private:
    std::function<dealii::Tensor<1, 2>(const Point<2> &)> field;
    unsigned int axis;
  };

  // The stream-function projection removes the gradient part of a flux:
  // curl psi_h converges to curl psi_0 at the order of psi's elements
  // (cubic: h^3 in L2), has no divergence and no flux through the boundary
  // to rounding, while the L2 projections of q's components have both.
  TEST(BedMesh, SolenoidalProjectionRemovesTheGradientPart)
  {
    HelmholtzField field;
    field.bed = tilted_bed(30, -0.3 * radius);
    auto total = [&](const Point<2> &p) { return field.total(p); };
    auto solenoidal = [&](const Point<2> &p) { return field.solenoidal(p); };
    const Component q_x(total, 0), q_z(total, 1), u_x(solenoidal, 0), u_z(solenoidal, 1);
    const dealii::Functions::ZeroFunction<2> zero;
    std::vector<double> distances;
    for (const unsigned int refinements : {3u, 4u})
      {
        dealii::Triangulation<2> mesh;
        coupling::make_bed_mesh(field.bed, refinements, mesh);
        const coupling::SolenoidalProjection stream(mesh, 2);
        const auto psi = stream.project(q_x, q_z);
        const coupling::FluxDefect after = stream.defect(psi);
        EXPECT_LT(after.divergence, 1e-9);
        EXPECT_LT(after.boundary_flux, 1e-9);
        // A zero psi is a zero flux: its distance from u is ||u||.
        distances.push_back(stream.l2_distance(psi, u_x, u_z) /
                            stream.l2_distance(dealii::Vector<double>(psi.size()), u_x, u_z));

        const coupling::BedProjection<2> projection(mesh, 2);
        const coupling::FluxDefect before =
            coupling::flux_defect(projection, projection.project(q_x), projection.project(q_z));
        EXPECT_GT(before.divergence, 0.5);
        EXPECT_GT(before.boundary_flux, 0.1);
        std::cout << "refinements " << refinements << ": before " << before.divergence << ", "
                  << before.boundary_flux << "; after " << after.divergence << ", "
                  << after.boundary_flux << "; distance " << distances.back() << "\n";
      }
    EXPECT_LT(distances.back(), 1e-3);
    EXPECT_GT(std::log2(distances[0] / distances[1]), 2.9);
  }
  // The 3-D bed is the segment times the drum's length: its volume and the
  // areas of its drum wall, free surface and end walls, with a quadratic
  // mapping of the cylindrical wall, and every cell the right way round.
  TEST(BedMesh, ThreeDimensionalBedIsTheSegmentOverTheLength)
  {
    const coupling::BedRegion bed = tilted_bed(35, -0.3 * radius);
    const double half_length = 0.4 * radius;
    dealii::Triangulation<3> mesh;
    coupling::make_bed_mesh(bed, 2, half_length, 0, mesh);
    const dealii::MappingQ<3> mapping(3);
    const dealii::FE_Q<3> fe(1);
    dealii::DoFHandler<3> dofs(mesh);
    dofs.distribute_dofs(fe);
    dealii::FEValues<3> cell_values(mapping, fe, dealii::QGauss<3>(4), dealii::update_JxW_values);
    dealii::FEFaceValues<3> face_values(mapping, fe, dealii::QGauss<2>(4),
                                        dealii::update_JxW_values);
    double volume = 0;
    std::map<dealii::types::boundary_id, double> area;
    for (const auto &cell : dofs.active_cell_iterators())
      {
        EXPECT_GT(cell->measure(), 0);
        cell_values.reinit(cell);
        for (const unsigned int q : cell_values.quadrature_point_indices())
          volume += cell_values.JxW(q);
        for (const unsigned int f : cell->face_indices())
          if (cell->face(f)->at_boundary())
            {
              face_values.reinit(cell, f);
              for (const unsigned int q : face_values.quadrature_point_indices())
                area[cell->face(f)->boundary_id()] += face_values.JxW(q);
            }
      }
    const double half_angle = std::acos(-bed.offset / radius);
    const double length = 2 * half_length;
    EXPECT_EQ(area.size(), 3u);
    EXPECT_NEAR(volume / (bed.area() * length), 1.0, 1e-6);
    EXPECT_NEAR(area[coupling::drum_wall] / (2 * radius * half_angle * length), 1.0, 1e-6);
    EXPECT_NEAR(area[coupling::free_surface] / (2 * radius * std::sin(half_angle) * length), 1.0,
                1e-12);
    EXPECT_NEAR(area[coupling::lateral_walls] / (2 * bed.area()), 1.0, 1e-6);
  }
  // Asked for layers, the bed is the same segment over the length in that
  // many layers of cells, each the section's cell times 2L / layers.
  TEST(BedMesh, ThreeDimensionalBedTakesTheAxialLayersAsked)
  {
    const coupling::BedRegion bed = tilted_bed(35, -0.3 * radius);
    const double half_length = 0.4 * radius;
    dealii::Triangulation<2> section;
    coupling::make_bed_mesh(bed, 2, section);
    dealii::Triangulation<3> as_wide, layered;
    coupling::make_bed_mesh(bed, 2, half_length, 0, as_wide);
    coupling::make_bed_mesh(bed, 2, half_length, 5, layered);
    EXPECT_EQ(layered.n_active_cells(), 5 * section.n_active_cells());
    EXPECT_GT(as_wide.n_active_cells(), layered.n_active_cells());
    const double volume = dealii::GridTools::volume(as_wide);
    EXPECT_NEAR(dealii::GridTools::volume(layered) / volume, 1.0, 1e-12);
    for (const auto &cell : layered.active_cell_iterators())
      {
        double low = INFINITY, high = -INFINITY;
        for (const unsigned int v : cell->vertex_indices())
          {
            low = std::min(low, cell->vertex(v)[1]);
            high = std::max(high, cell->vertex(v)[1]);
          }
        EXPECT_NEAR(high - low, 2 * half_length / 5, 1e-12 * half_length);
      }
  }
  class SmoothField3d : public dealii::Function<3>
  {
  public:
    double value(const Point<3> &p, unsigned int = 0) const override
    {
      const double x = p[0] / radius, y = p[1] / radius, z = p[2] / radius;
      return std::sin(3 * x) * std::cos(2 * z) + x * y + std::cos(4 * y);
    }
  };

  // In 3-D the projection onto Q1 converges as h^2 too, and the volume
  // grid's trilinear interpolant reproduces a linear field.
  TEST(BedMesh, ProjectionConvergesInThreeDimensions)
  {
    const coupling::BedRegion bed = tilted_bed(35, -0.3 * radius);
    const SmoothField3d field;
    std::vector<double> errors;
    for (const unsigned int refinements : {1u, 2u, 3u})
      {
        dealii::Triangulation<3> mesh;
        coupling::make_bed_mesh(bed, refinements, 0.4 * radius, 0, mesh);
        const coupling::BedProjection<3> projection(mesh, 1);
        errors.push_back(projection.l2_error(field, projection.project(field)));
      }
    std::cout << "3-D Q1 L2 errors " << errors[0] << ", " << errors[1] << ", " << errors[2] << "\n";
    for (std::size_t r = 1; r < errors.size(); ++r)
      EXPECT_GT(std::log2(errors[r - 1] / errors[r]), 1.9) << errors[r - 1] << " -> " << errors[r];

    coupling::Grid grid;
    grid.coordinates = coupling::Coordinates::volume;
    grid.spacing = radius / 10;
    grid.origin = {-radius, -radius, -radius};
    grid.n = {21, 21, 21};
    std::vector<double> values;
    for (std::size_t i = 0; i < 21; ++i)
      for (std::size_t j = 0; j < 21; ++j)
        for (std::size_t k = 0; k < 21; ++k)
          values.push_back(1 + 2 * (i * grid.spacing - radius) / radius -
                           3 * (j * grid.spacing - radius) / radius +
                           0.5 * (k * grid.spacing - radius) / radius);
    const coupling::GridFunction<3> linear(grid, values);
    EXPECT_NEAR(linear.value(Point<3>(0.31 * radius, -0.47 * radius, 0.12 * radius)),
                1 + 2 * 0.31 + 3 * 0.47 + 0.5 * 0.12, 1e-12);
  }
  /// A 3-D flux: the 2-D field's solenoidal part in every slice (no y
  /// component, so no flux through the end walls either) plus a gradient.
  class Flux3d : public dealii::Function<3>
  {
  public:
    Flux3d(const HelmholtzField &field, unsigned int axis, bool with_gradient)
        : field(field)
        , axis(axis)
        , with_gradient(with_gradient)
    {
    }
    double value(const Point<3> &p, unsigned int = 0) const override
    {
      const Point<2> section(p[0], p[2]);
      const dealii::Tensor<1, 2> u = field.solenoidal(section);
      const double solenoidal = axis == 0 ? u[0] : axis == 2 ? u[1] : 0.0;
      if (!with_gradient)
        return solenoidal;
      // g = U (x^2 + y^2 + x z) / R: div grad g = 4 U / R, flux through every boundary.
      const double gradient = axis == 0 ? 2 * p[0] + p[2] : axis == 1 ? 2 * p[1] : p[0];
      return solenoidal + field.speed / radius * gradient;
    }

  private:
    const HelmholtzField &field;
    unsigned int axis;
    bool with_gradient;
  };

  // The weak Leray projection, in 3-D: u = q - grad phi is divergence-free
  // and without boundary flux when tested with the elements (to rounding,
  // where q had a residual of order one), and converges to q's solenoidal
  // part as the mesh is refined.
  TEST(BedMesh, WeakLerayProjectionInThreeDimensions)
  {
    HelmholtzField field;
    field.bed = tilted_bed(30, -0.3 * radius);
    const Flux3d q_x(field, 0, true), q_y(field, 1, true), q_z(field, 2, true);
    const Flux3d s_x(field, 0, false), s_y(field, 1, false), s_z(field, 2, false);
    const std::vector<const dealii::Function<3> *> q{&q_x, &q_y, &q_z};
    const std::array<const dealii::Function<3> *, 3> target{{&s_x, &s_y, &s_z}};
    std::vector<double> distances;
    for (const unsigned int refinements : {2u, 3u})
      {
        dealii::Triangulation<3> mesh;
        coupling::make_bed_mesh(field.bed, refinements, 0.4 * radius, 0, mesh);
        const coupling::WeakLerayProjection<3> leray(mesh, 1);
        const auto phi = leray.potential(q);
        EXPECT_LT(leray.weak_divergence(q, phi), 1e-10);
        EXPECT_EQ(leray.weak_divergence(q, dealii::Vector<double>(phi.size())), 1.0);
        const coupling::BedProjection<3> projection(mesh, 1);
        double error = 0, norm = 0;
        for (unsigned int a = 0; a < 3; ++a)
          {
            const auto u_a = projection.project_corrected(*q[a], leray.dofs(), phi, a);
            error += std::pow(projection.l2_error(*target[a], u_a), 2);
            norm +=
                std::pow(projection.l2_error(*target[a], dealii::Vector<double>(u_a.size())), 2);
          }
        distances.push_back(std::sqrt(error / norm));
      }
    std::cout << "3-D weak Leray: distance to the solenoidal part " << distances[0] << ", "
              << distances[1] << "\n";
    EXPECT_LT(distances[1], 0.1);
    EXPECT_GT(distances[0] / distances[1], 1.6);
  }
} // namespace
