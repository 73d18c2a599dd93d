#pragma once

#include <dem/particle_set.h>

#include <array>
#include <cmath>
#include <filesystem>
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
  /// A sphere near a shared edge or vertex finds the same closest point in
  /// every triangle that shares it; contacts are therefore reduced to one per
  /// feature: a face contact hides the edge and vertex contacts of its own
  /// triangle's edges and vertices, an edge contact hides those of its two
  /// vertices, and identical edge or vertex contacts count once. A sphere on a
  /// flat plate of many triangles thus feels one contact wherever it sits
  /// (Lethe #1746), and the force is continuous across facet boundaries.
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

    /// Appends to @p candidates the triangles closer than @p reach to @p x.
    void find_candidates(const Vector &x, double reach, std::vector<int> &candidates) const;

    /// Calls @p visit(point, normal, overlap) once per contact feature of the
    /// sphere (@p x, @p radius) with the listed triangles (drum frame).
    template <typename Visit>
    void for_each_contact(const Vector &x, double radius, const int *candidates, int n_candidates,
                          Visit &&visit) const;

    std::size_t n_triangles() const { return triangles.size(); }
    const std::vector<Vector> &vertex_positions() const { return vertices; }

  private:
    enum class Feature : unsigned char
    {
      face,
      edge,
      vertex
    };

    struct ClosestPoint
    {
      Vector point;
      Feature feature;
      std::array<int, 2>
          key; ///< face: triangle, -1; edge: its two vertices, sorted; vertex: it, -1
    };

    ClosestPoint closest_point(const Vector &x, int triangle) const;
    bool triangle_has_vertex(int triangle, int vertex) const;

    std::vector<Vector> vertices;
    std::vector<std::array<int, 3>> triangles;
    std::vector<Vector> centres; ///< of each triangle's bounding sphere
    std::vector<double> radii;   ///< of each triangle's bounding sphere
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
    double angle = 0;            ///< the drum's angle [rad]: lab = R_y(angle) drum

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
      return std::hypot(x.x(), x.z()) < containment_radius &&
             std::abs(x.y()) < containment_half_length;
    }

    int cylinder_index() const { return static_cast<int>(planes.size()); }
    int mesh_index() const { return static_cast<int>(planes.size()) + 1; }

    Vector velocity_at(const Vector &p) const
    {
      return {angular_velocity * p.z(), 0.0, -angular_velocity * p.x()};
    }
    Vector to_drum_frame(const Vector &x) const { return rotate(x, -angle); }
    Vector to_lab_frame(const Vector &x) const { return rotate(x, angle); }

    static Vector rotate(const Vector &x, double angle)
    {
      const double c = std::cos(angle);
      const double s = std::sin(angle);
      return {c * x.x() + s * x.z(), x.y(), -s * x.x() + c * x.z()};
    }
  };

  template <typename Visit>
  void TriangleMesh::for_each_contact(const Vector &x, double radius, const int *candidates,
                                      int n_candidates, Visit &&visit) const
  {
    constexpr int max_touching = 16;
    ClosestPoint touching[max_touching];
    int n_touching = 0;
    for (int c = 0; c < n_candidates && n_touching < max_touching; ++c)
      {
        const ClosestPoint closest = closest_point(x, candidates[c]);
        if ((x - closest.point).squaredNorm() < radius * radius)
          touching[n_touching++] = closest;
      }

    auto hidden = [&](const ClosestPoint &contact, int index) {
      for (int other = 0; other < n_touching; ++other)
        {
          const ClosestPoint &o = touching[other];
          if (contact.feature == Feature::face)
            return false;
          if (o.feature == Feature::face)
            {
              const bool shares = contact.feature == Feature::edge
                                      ? triangle_has_vertex(o.key[0], contact.key[0]) &&
                                            triangle_has_vertex(o.key[0], contact.key[1])
                                      : triangle_has_vertex(o.key[0], contact.key[0]);
              if (shares)
                return true;
            }
          else if (o.feature == Feature::edge && contact.feature == Feature::vertex &&
                   (o.key[0] == contact.key[0] || o.key[1] == contact.key[0]))
            return true;
          else if (o.feature == contact.feature && o.key == contact.key && other < index)
            return true;
        }
      return false;
    };

    for (int c = 0; c < n_touching; ++c)
      if (!hidden(touching[c], c))
        {
          const Vector offset = x - touching[c].point;
          const double distance = offset.norm();
          if (distance > 0)
            visit(touching[c].point, Vector(offset / distance), radius - distance);
        }
  }
} // namespace dem
