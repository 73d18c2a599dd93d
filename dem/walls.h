#pragma once

#include <dem/particle_set.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

namespace dem
{
  /// A sphere touching a wall.
  struct WallContact
  {
    Vector normal;  ///< unit, from the contact point towards the particle's centre
    double overlap; ///< > 0
    Vector point;   ///< contact point on the wall, lab frame
    int wall;       ///< which wall (Walls::index_of_...), so histories follow it
  };

  /// A flat wall: the half-space behind it is solid.
  struct PlaneWall
  {
    Vector point;
    Vector normal; ///< unit, pointing into the particles' side

    std::optional<WallContact> contact(const Vector &x, double radius, int wall) const;
  };

  /// The drum's exact cylinder: axis along y through the origin, the
  /// particles inside.
  struct CylinderWall
  {
    double radius;

    std::optional<WallContact> contact(const Vector &x, double radius, int wall) const;
  };

  /// A rigid surface of triangles with shared vertices, stored in the drum
  /// frame, so a turning drum needs no update of its geometry.
  ///
  /// A sphere near a shared edge or vertex finds the same closest point, or
  /// nearly the same, in every triangle around it; one contact per triangle
  /// would double the force on a flat plate (Lethe #1746) and make it depend
  /// on the triangulation (PhasicFlow #242). Of the touching triangles, taken
  /// deepest first, one gives a contact only if it is not part of the surface
  /// of a deeper contact: its closest point must lie in front of the deeper
  /// one's tangent plane (which removes the other triangles of a flat plate,
  /// whatever their edges and vertices, and the edges of a convex fold), and
  /// its normal must differ by more than 30 degrees (which merges the facets
  /// of a nearly flat concave fold, as inside the drum, into their deepest).
  /// The merged group's overlap is its deepest member's, its normal the
  /// overlap-weighted mean of the members' normals. Each triangle's overlap,
  /// r minus the distance to its closest point, is continuous in the
  /// particle's position, and members join or leave a group with a vanishing
  /// overlap: force magnitude and direction are continuous across facet
  /// boundaries, exact on a flat plate wherever the sphere sits, and radial
  /// at the bottom of a concave fold, where a sphere turning with the drum
  /// rests. A corner between walls at 30 degrees or more, such as shell and
  /// end cap, keeps one contact per wall.
  class TriangleMesh
  {
  public:
    TriangleMesh(std::vector<Vector> vertices, std::vector<std::array<int, 3>> triangles);

    /// The drum as a shell of 2 n_segments triangles along y, |y| <= length/2,
    /// optionally closed by two fans of n_segments triangles (the end caps).
    static TriangleMesh drum(double radius, double length, int n_segments, bool with_end_caps);

    /// Reads an ASCII or binary STL file, welding vertices closer than
    /// 1e-9 of the mesh's size. Throws InputError naming the file on bad input.
    static TriangleMesh read_stl(const std::filesystem::path &file);

    /// Makes contact one-sided, for the inside of a drum about the y axis
    /// through the origin: the triangles' normals turned, all together, to
    /// the side that most of the surface (by area) turns to the axis and the
    /// drum's middle (the file's winding decides for faces that look along
    /// the shell, such as a lifter's), and a sphere whose centre lies on or
    /// behind a triangle's plane gets no contact from it. Two-sided, a sphere
    /// whose centre crossed the shell was pushed further out; one-sided, it
    /// leaves the drum and the run counts it as lost.
    void face_the_axis();

    bool is_one_sided() const { return one_sided; }

    /// Appends to @p candidates the triangles closer than @p reach to @p x.
    void find_candidates(const Vector &x, double reach, std::vector<int> &candidates) const;

    /// Calls @p visit(point, normal, overlap) once per contact of the sphere
    /// (@p x, @p radius) with the listed triangles (drum frame).
    template <typename Visit>
    void for_each_contact(const Vector &x, double radius, const int *candidates, int n_candidates,
                          Visit &&visit) const;

    std::size_t n_triangles() const { return triangles.size(); }
    const std::vector<Vector> &vertex_positions() const { return vertices; }
    const std::vector<std::array<int, 3>> &triangle_vertices() const { return triangles; }

    /// The point of @p triangle closest to @p x.
    Vector closest_point(const Vector &x, int triangle) const;

  private:
    std::vector<Vector> vertices;
    std::vector<std::array<int, 3>> triangles;
    std::vector<Vector> centres;      ///< of each triangle's bounding sphere
    std::vector<double> radii;        ///< of each triangle's bounding sphere
    std::vector<Vector> unit_normals; ///< of each triangle's plane (zero if degenerate)
    bool one_sided = false;           ///< contact only in front of a triangle's plane

    /// A uniform grid of cells over the mesh's bounding box, each listing the
    /// triangles whose bounding box overlaps it: find_candidates looks only
    /// at the triangles of the cells a sphere's box overlaps, not at all of
    /// them (a drum's interior cells list none).
    struct CellIndex
    {
      Vector origin = Vector::Zero();
      double cell_size = 1;
      std::array<long, 3> n_cells{{1, 1, 1}};
      std::vector<std::uint32_t> start; ///< CSR into triangles, per cell
      std::vector<int> triangles;

      long coordinate(double x, int d) const;
    };
    /// Shared by copies of the mesh (it never changes once built).
    std::shared_ptr<const CellIndex> cells;
    void index_cells();
  };

  /// Every wall of a scene. All of them turn together with the drum at
  /// angular_velocity about the y axis through the origin, so the wall
  /// velocity at a contact point p is omega x p on the shell and on the end
  /// caps alike (Lethe #896, #1422).
  struct Walls
  {
    std::vector<PlaneWall> planes;
    std::optional<CylinderWall> cylinder;
    std::optional<TriangleMesh> mesh;
    double angular_velocity = 0; ///< Omega [rad/s], positive about +y

    /// A particle whose centre is farther than this from the axis, or farther
    /// than containment_half_length from the middle along y, or behind a
    /// plane, has left the drum.
    double containment_radius = INFINITY;
    double containment_half_length = INFINITY;

    bool contains(const Vector &x) const
    {
      for (const auto &plane : planes)
        if ((x - plane.point).dot(plane.normal) < 0)
          return false;
      return x.x() * x.x() + x.z() * x.z() < containment_radius * containment_radius &&
             std::abs(x.y()) < containment_half_length;
    }

    /// The drum's angle [rad]: lab = R_y(angle) drum.
    double angle() const { return drum_angle; }
    void set_angle(double angle)
    {
      drum_angle = angle;
      cosine = std::cos(angle);
      sine = std::sin(angle);
    }

    int cylinder_index() const { return static_cast<int>(planes.size()); }
    int mesh_index() const { return static_cast<int>(planes.size()) + 1; }

    Vector velocity_at(const Vector &p) const
    {
      return {angular_velocity * p.z(), 0.0, -angular_velocity * p.x()};
    }
    Vector to_drum_frame(const Vector &x) const
    {
      return {cosine * x.x() - sine * x.z(), x.y(), sine * x.x() + cosine * x.z()};
    }
    Vector to_lab_frame(const Vector &x) const
    {
      return {cosine * x.x() + sine * x.z(), x.y(), -sine * x.x() + cosine * x.z()};
    }

    static Vector rotate(const Vector &x, double angle)
    {
      const double c = std::cos(angle);
      const double s = std::sin(angle);
      return {c * x.x() + s * x.z(), x.y(), -s * x.x() + c * x.z()};
    }

  private:
    // The angle with its cosine and sine, which every particle's turn into
    // the drum frame needs, once per step rather than once per particle.
    double drum_angle = 0;
    double cosine = 1;
    double sine = 0;
  };

  inline std::optional<WallContact> PlaneWall::contact(const Vector &x, double r, int wall) const
  {
    const double distance = (x - point).dot(normal);
    if (distance >= r)
      return std::nullopt;
    return WallContact{normal, r - distance, Vector(x - distance * normal), wall};
  }

  inline std::optional<WallContact> CylinderWall::contact(const Vector &x, double r, int wall) const
  {
    const double from_axis = std::sqrt(x.x() * x.x() + x.z() * x.z());
    if (from_axis + r <= radius || from_axis == 0)
      return std::nullopt;
    const Vector outward(x.x() / from_axis, 0, x.z() / from_axis);
    return WallContact{-outward, from_axis + r - radius,
                       Vector(radius * outward + Vector(0, x.y(), 0)), wall};
  }

  inline Vector TriangleMesh::closest_point(const Vector &p, int triangle) const
  {
    // Voronoi regions of the triangle (Ericson, Real-Time Collision Detection, 5.1.5).
    const auto &t = triangles[triangle];
    const Vector &a = vertices[t[0]];
    const Vector &b = vertices[t[1]];
    const Vector &c = vertices[t[2]];
    const Vector ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0)
      return a;
    const Vector bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3)
      return b;
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0)
      return a + d1 / (d1 - d3) * ab;
    const Vector cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6)
      return c;
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0)
      return a + d2 / (d2 - d6) * ac;
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
      return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
    const double denominator = 1.0 / (va + vb + vc);
    return a + ab * (vb * denominator) + ac * (vc * denominator);
  }
  template <typename Visit>
  void TriangleMesh::for_each_contact(const Vector &x, double radius, const int *candidates,
                                      int n_candidates, Visit &&visit) const
  {
    constexpr int max_touching = 32;
    constexpr double same_surface = 0.8660254037844386; // cos(30 degrees)
    struct Touch
    {
      Vector point;
      Vector normal;
      double overlap;
    } touching[max_touching];
    int n_touching = 0;
    for (int c = 0; c < n_candidates; ++c)
      {
        // A sphere at least its radius from the triangle's plane cannot touch
        // it: most candidates end here, without the closest point.
        const int t = candidates[c];
        const double height = unit_normals[t].dot(x - vertices[triangles[t][0]]);
        if (height * height >= radius * radius || (one_sided && height <= 0))
          continue;
        const Vector point = closest_point(x, t);
        const Vector offset = x - point;
        const double distance_squared = offset.squaredNorm();
        if (distance_squared >= radius * radius || distance_squared == 0)
          continue;
        const double distance = std::sqrt(distance_squared);
        const Touch touch{point, offset / distance, radius - distance};
        if (n_touching < max_touching)
          touching[n_touching++] = touch;
        else
          {
            // More touching triangles than room (the fan of an end cap): keep the deepest.
            Touch *shallowest = std::min_element(
                touching, touching + max_touching,
                [](const Touch &a, const Touch &b) { return a.overlap < b.overlap; });
            if (touch.overlap > shallowest->overlap)
              *shallowest = touch;
          }
      }
    // Deepest first. A contact is part of the surface of a deeper one if its
    // point lies on or behind that one's tangent plane (coplanar triangles,
    // and the edges of a convex fold): it is dropped. Within 30 degrees of a
    // deeper one (the facets of a nearly flat concave fold) it joins that
    // one's group, whose normal is the overlap-weighted mean of its members'.
    std::sort(touching, touching + n_touching,
              [](const Touch &a, const Touch &b) { return a.overlap > b.overlap; });
    const double on_plane = 1e-9 * radius;
    Vector group_normal[max_touching];
    bool leads[max_touching];
    for (int c = 0; c < n_touching; ++c)
      {
        int group = -1;
        bool dropped = false;
        for (int deeper = 0; deeper < c && !dropped; ++deeper)
          if (leads[deeper])
            {
              dropped = (touching[c].point - touching[deeper].point).dot(touching[deeper].normal) <=
                        on_plane;
              if (group < 0 && touching[deeper].normal.dot(touching[c].normal) > same_surface)
                group = deeper;
            }
        leads[c] = !dropped && group < 0;
        if (leads[c])
          group_normal[c] = touching[c].overlap * touching[c].normal;
        else if (!dropped)
          group_normal[group] += touching[c].overlap * touching[c].normal;
      }
    for (int c = 0; c < n_touching; ++c)
      if (leads[c])
        {
          const Vector normal = group_normal[c].normalized();
          visit(Vector(x - (radius - touching[c].overlap) * normal), normal, touching[c].overlap);
        }
  }
} // namespace dem
