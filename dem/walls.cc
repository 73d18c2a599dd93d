#include <base/input_error.h>
#include <dem/walls.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

namespace dem
{
  TriangleMesh::TriangleMesh(std::vector<Vector> vertex_positions,
                             std::vector<std::array<int, 3>> triangle_vertices)
      : vertices(std::move(vertex_positions))
      , triangles(std::move(triangle_vertices))
  {
    for (const auto &t : triangles)
      {
        const Vector centre = (vertices[t[0]] + vertices[t[1]] + vertices[t[2]]) / 3.0;
        double radius = 0;
        for (int v : t)
          radius = std::max(radius, (vertices[v] - centre).norm());
        centres.push_back(centre);
        radii.push_back(radius);
        const Vector normal =
            (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
        unit_normals.push_back(normal.norm() > 0 ? Vector(normal.normalized()) : Vector::Zero());
      }
  }

  void TriangleMesh::face_the_axis()
  {
    // The area-weighted vote of the triangles: a shell triangle faces the axis
    // where its normal points against its centre's radial direction, an end
    // cap's where it points towards the middle, y = 0; both are
    // n . (-centre) > 0.
    double vote = 0;
    for (std::size_t t = 0; t < triangles.size(); ++t)
      {
        const auto &v = triangles[t];
        const double area =
            0.5 * (vertices[v[1]] - vertices[v[0]]).cross(vertices[v[2]] - vertices[v[0]]).norm();
        vote -= area * unit_normals[t].dot(centres[t]);
      }
    if (vote < 0)
      for (Vector &normal : unit_normals)
        normal = -normal;
    one_sided = true;
  }

  TriangleMesh TriangleMesh::drum(double radius, double length, int n_segments, bool with_end_caps)
  {
    std::vector<Vector> vertices;
    std::vector<std::array<int, 3>> triangles;
    // Vertex 2k lies on the left rim (y = -L), 2k + 1 on the right one, at angle 2 pi k / n.
    for (int k = 0; k < n_segments; ++k)
      {
        const double angle = 2 * M_PI * k / n_segments;
        for (double y : {-0.5 * length, 0.5 * length})
          vertices.emplace_back(radius * std::cos(angle), y, radius * std::sin(angle));
      }
    for (int k = 0; k < n_segments; ++k)
      {
        const int next = (k + 1) % n_segments;
        triangles.push_back({2 * k, 2 * next, 2 * next + 1});
        triangles.push_back({2 * k, 2 * next + 1, 2 * k + 1});
      }
    if (with_end_caps)
      {
        const int left_centre = static_cast<int>(vertices.size());
        vertices.emplace_back(0, -0.5 * length, 0);
        vertices.emplace_back(0, 0.5 * length, 0);
        for (int k = 0; k < n_segments; ++k)
          {
            const int next = (k + 1) % n_segments;
            triangles.push_back({left_centre, 2 * next, 2 * k});
            triangles.push_back({left_centre + 1, 2 * k + 1, 2 * next + 1});
          }
      }
    return TriangleMesh(std::move(vertices), std::move(triangles));
  }

  namespace
  {
    std::vector<std::array<Vector, 3>> read_ascii_stl(std::istream &in,
                                                      const std::filesystem::path &file)
    {
      std::vector<std::array<Vector, 3>> facets;
      std::array<Vector, 3> facet;
      int n_vertices = 0;
      std::string word;
      while (in >> word)
        {
          if (word == "vertex")
            {
              Vector &v = facet[n_vertices % 3];
              if (!(in >> v.x() >> v.y() >> v.z()))
                throw base::InputError(file.string() + ": malformed vertex in facet " +
                                       std::to_string(facets.size() + 1));
              if (++n_vertices % 3 == 0)
                facets.push_back(facet);
            }
          else if (word == "endloop" && n_vertices % 3 != 0)
            throw base::InputError(file.string() + ": facet " + std::to_string(facets.size() + 1) +
                                   " does not have 3 vertices");
        }
      return facets;
    }

    std::vector<std::array<Vector, 3>> read_binary_stl(const std::string &bytes,
                                                       const std::filesystem::path &file)
    {
      std::uint32_t n_facets = 0;
      std::memcpy(&n_facets, bytes.data() + 80, 4);
      if (bytes.size() < 84 + 50 * std::size_t(n_facets))
        throw base::InputError(file.string() + ": binary STL announces " +
                               std::to_string(n_facets) + " facets but is truncated");
      std::vector<std::array<Vector, 3>> facets(n_facets);
      for (std::uint32_t f = 0; f < n_facets; ++f)
        for (int v = 0; v < 3; ++v)
          for (int d = 0; d < 3; ++d)
            {
              float value;
              std::memcpy(&value, bytes.data() + 84 + 50 * f + 12 * (v + 1) + 4 * d, 4);
              facets[f][v][d] = value;
            }
      return facets;
    }
  } // namespace

  TriangleMesh TriangleMesh::read_stl(const std::filesystem::path &file)
  {
    std::ifstream in(file, std::ios::binary);
    if (!in)
      throw base::InputError("cannot read wall mesh file " + file.string());
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // Some exporters start binary files with "solid" too: a file whose size
    // matches the facet count in its header is binary.
    std::uint32_t n_binary_facets = 0;
    if (bytes.size() >= 84)
      std::memcpy(&n_binary_facets, bytes.data() + 80, 4);
    const bool binary =
        bytes.size() >= 84 && bytes.size() == 84 + 50 * std::size_t(n_binary_facets);
    const bool ascii =
        !binary && bytes.compare(0, 5, "solid") == 0 && bytes.find("facet") != std::string::npos;
    if (!ascii && bytes.size() < 84)
      throw base::InputError(file.string() + " is not an STL file");
    std::istringstream text(bytes);
    const auto facets = ascii ? read_ascii_stl(text, file) : read_binary_stl(bytes, file);
    if (facets.empty())
      throw base::InputError(file.string() + " holds no triangles");

    // Weld vertices that coincide to within a tolerance relative to the mesh size.
    Vector low = facets[0][0], high = facets[0][0];
    for (const auto &facet : facets)
      for (const auto &v : facet)
        {
          low = low.cwiseMin(v);
          high = high.cwiseMax(v);
        }
    const double tolerance = 1e-9 * std::max((high - low).norm(), 1e-300);
    std::map<std::array<long long, 3>, int> index_of;
    std::vector<Vector> vertices;
    std::vector<std::array<int, 3>> triangles;
    for (const auto &facet : facets)
      {
        std::array<int, 3> triangle;
        for (int v = 0; v < 3; ++v)
          {
            const std::array<long long, 3> key{std::llround((facet[v].x() - low.x()) / tolerance),
                                               std::llround((facet[v].y() - low.y()) / tolerance),
                                               std::llround((facet[v].z() - low.z()) / tolerance)};
            const auto [it, inserted] = index_of.emplace(key, static_cast<int>(vertices.size()));
            if (inserted)
              vertices.push_back(facet[v]);
            triangle[v] = it->second;
          }
        if (triangle[0] != triangle[1] && triangle[1] != triangle[2] && triangle[0] != triangle[2])
          triangles.push_back(triangle);
      }
    return TriangleMesh(std::move(vertices), std::move(triangles));
  }

  void TriangleMesh::find_candidates(const Vector &x, double reach,
                                     std::vector<int> &candidates) const
  {
    for (std::size_t t = 0; t < triangles.size(); ++t)
      {
        const double bound = radii[t] + reach;
        if ((x - centres[t]).squaredNorm() < bound * bound &&
            (x - closest_point(x, static_cast<int>(t))).squaredNorm() < reach * reach)
          candidates.push_back(static_cast<int>(t));
      }
  }

} // namespace dem
