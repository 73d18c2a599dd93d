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
    index_cells();
  }

  long TriangleMesh::CellIndex::coordinate(double x, int d) const
  {
    const double c = std::floor((x - origin[d]) / cell_size);
    // Not a number (a state the blow-up check is about to report) goes to 0.
    return !(c >= 0) ? 0 : c >= n_cells[d] ? n_cells[d] - 1 : static_cast<long>(c);
  }

  void TriangleMesh::index_cells()
  {
    if (triangles.empty())
      return;
    Vector low = vertices[triangles[0][0]], high = low;
    for (const auto &t : triangles)
      for (int v : t)
        {
          low = low.cwiseMin(vertices[v]);
          high = high.cwiseMax(vertices[v]);
        }
    // 32 cells along the longest side: a drum's shell facets then fall in
    // the cells next to the shell, its end caps in those next to the caps.
    constexpr double cells_along_longest = 32;
    auto index = std::make_shared<CellIndex>();
    CellIndex &cells = *index;
    cells.origin = low;
    cells.cell_size = std::max((high - low).maxCoeff() / cells_along_longest, 1e-300);
    for (int d = 0; d < 3; ++d)
      cells.n_cells[d] = std::max(1L, static_cast<long>((high[d] - low[d]) / cells.cell_size) + 1);
    // Two passes over the triangles' cell boxes: count, then fill (CSR).
    auto for_each_cell_of = [&](std::size_t t, auto &&visit) {
      Vector box_low = vertices[triangles[t][0]], box_high = box_low;
      for (int v : triangles[t])
        {
          box_low = box_low.cwiseMin(vertices[v]);
          box_high = box_high.cwiseMax(vertices[v]);
        }
      for (long k = cells.coordinate(box_low[2], 2); k <= cells.coordinate(box_high[2], 2); ++k)
        for (long j = cells.coordinate(box_low[1], 1); j <= cells.coordinate(box_high[1], 1); ++j)
          for (long i = cells.coordinate(box_low[0], 0); i <= cells.coordinate(box_high[0], 0); ++i)
            visit((k * cells.n_cells[1] + j) * cells.n_cells[0] + i);
    };
    const long n_cells = cells.n_cells[0] * cells.n_cells[1] * cells.n_cells[2];
    cells.start.assign(n_cells + 1, 0);
    for (std::size_t t = 0; t < triangles.size(); ++t)
      for_each_cell_of(t, [&](long cell) { ++cells.start[cell + 1]; });
    for (long c = 0; c < n_cells; ++c)
      cells.start[c + 1] += cells.start[c];
    cells.triangles.resize(cells.start.back());
    std::vector<std::uint32_t> fill(cells.start.begin(), cells.start.end() - 1);
    for (std::size_t t = 0; t < triangles.size(); ++t)
      for_each_cell_of(t, [&](long cell) { cells.triangles[fill[cell]++] = static_cast<int>(t); });
    this->cells = std::move(index);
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
    if (triangles.empty())
      return;
    // The triangles listed in the cells that the sphere's box overlaps (a
    // triangle within reach has a point in the box, so its own box overlaps
    // one of those cells), once each and in ascending order, as a loop over
    // every triangle would give them; then the exact test.
    const CellIndex &cells = *this->cells;
    const std::size_t first = candidates.size();
    std::array<long, 3> low, high;
    for (int d = 0; d < 3; ++d)
      {
        low[d] = cells.coordinate(x[d] - reach, d);
        high[d] = cells.coordinate(x[d] + reach, d);
      }
    for (long k = low[2]; k <= high[2]; ++k)
      for (long j = low[1]; j <= high[1]; ++j)
        for (long i = low[0]; i <= high[0]; ++i)
          {
            const long cell = (k * cells.n_cells[1] + j) * cells.n_cells[0] + i;
            candidates.insert(candidates.end(), cells.triangles.begin() + cells.start[cell],
                              cells.triangles.begin() + cells.start[cell + 1]);
          }
    std::sort(candidates.begin() + first, candidates.end());
    const auto listed = std::unique(candidates.begin() + first, candidates.end());
    auto kept = candidates.begin() + first;
    for (auto t = candidates.begin() + first; t != listed; ++t)
      {
        const double bound = radii[*t] + reach;
        if ((x - centres[*t]).squaredNorm() < bound * bound &&
            (x - closest_point(x, *t)).squaredNorm() < reach * reach)
          *kept++ = *t;
      }
    candidates.erase(kept, candidates.end());
  }

} // namespace dem
