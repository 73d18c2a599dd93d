#include <dem/neighbor_search.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>

#include <omp.h>

namespace dem
{
  namespace
  {
    /// The particles of one level, counting-sorted by cell of a uniform grid.
    struct LevelGrid
    {
      double cell_size;
      double largest_radius;
      Vector origin;
      std::array<long, 3> n_cells;
      std::vector<std::uint32_t> cell_start; ///< CSR into members
      std::vector<std::uint32_t> members;

      long cell_index(long i, long j, long k) const
      {
        return (k * n_cells[1] + j) * n_cells[0] + i;
      }

      long coordinate(const Vector &x, int d) const
      {
        const long c = static_cast<long>(std::floor((x[d] - origin[d]) / cell_size));
        return std::clamp(c, 0L, n_cells[d] - 1);
      }
    };

    LevelGrid build_grid(const std::vector<Vector> &position, const std::vector<double> &radius,
                         const std::vector<std::uint32_t> &particles, double skin)
    {
      LevelGrid grid;
      grid.largest_radius = 0;
      Vector low = Vector::Constant(INFINITY), high = Vector::Constant(-INFINITY);
      for (auto p : particles)
        {
          grid.largest_radius = std::max(grid.largest_radius, radius[p]);
          low = low.cwiseMin(position[p]);
          high = high.cwiseMax(position[p]);
        }
      // Cells no smaller than 2 r_max + skin, and no more of them than a few
      // per particle: particles flung far apart (a blow-up, before it is
      // detected) must not exhaust the memory.
      const Vector extent = high - low;
      const double base = 2 * grid.largest_radius + skin;
      double n_minimum = 1;
      for (int d = 0; d < 3; ++d)
        n_minimum *= extent[d] / base + 1;
      const double cell_limit = 8.0 * particles.size() + 1e6;
      grid.cell_size = base * std::max(1.0, std::cbrt(n_minimum / cell_limit)) * (1 + 1e-12);
      for (int d = 0; d < 3; ++d)
        grid.cell_size = std::max(grid.cell_size, extent[d] / cell_limit);
      grid.origin = low;
      for (int d = 0; d < 3; ++d)
        grid.n_cells[d] = std::max(1L, static_cast<long>(extent[d] / grid.cell_size) + 1);

      const long n_cells = grid.n_cells[0] * grid.n_cells[1] * grid.n_cells[2];
      std::vector<long> cell_of(particles.size());
      grid.cell_start.assign(n_cells + 1, 0);
      for (std::size_t m = 0; m < particles.size(); ++m)
        {
          const Vector &x = position[particles[m]];
          cell_of[m] =
              grid.cell_index(grid.coordinate(x, 0), grid.coordinate(x, 1), grid.coordinate(x, 2));
          ++grid.cell_start[cell_of[m] + 1];
        }
      for (long c = 0; c < n_cells; ++c)
        grid.cell_start[c + 1] += grid.cell_start[c];
      grid.members.resize(particles.size());
      std::vector<std::uint32_t> fill(grid.cell_start.begin(), grid.cell_start.end() - 1);
      for (std::size_t m = 0; m < particles.size(); ++m)
        grid.members[fill[cell_of[m]]++] = particles[m];
      return grid;
    }
  } // namespace

  std::vector<ParticlePair> find_pairs_within(const std::vector<Vector> &position,
                                              const std::vector<double> &radius, double skin)
  {
    const std::size_t n = position.size();
    std::vector<ParticlePair> pairs;
    if (n < 2)
      return pairs;

    // Level of a particle: radii within a factor of 2 of the smallest radius of the level.
    const double smallest = *std::min_element(radius.begin(), radius.end());
    std::vector<int> level(n);
    int n_levels = 0;
    for (std::size_t p = 0; p < n; ++p)
      {
        level[p] = static_cast<int>(std::floor(std::log2(radius[p] / smallest) + 1e-12));
        n_levels = std::max(n_levels, level[p] + 1);
      }
    std::vector<std::vector<std::uint32_t>> members(n_levels);
    for (std::size_t p = 0; p < n; ++p)
      members[level[p]].push_back(static_cast<std::uint32_t>(p));
    std::vector<LevelGrid> grids;
    std::vector<int> grid_of_level(n_levels, -1);
    for (int l = 0; l < n_levels; ++l)
      if (!members[l].empty())
        {
          grid_of_level[l] = static_cast<int>(grids.size());
          grids.push_back(build_grid(position, radius, members[l], skin));
        }

    // Each thread searches a contiguous block of particles into its own
    // list; the lists are joined and sorted, so the result is the same for
    // any number of threads.
    std::vector<std::vector<ParticlePair>> found_by_thread(omp_get_max_threads());
#pragma omp parallel if (n >= 1000)
    {
      std::vector<ParticlePair> &found = found_by_thread[omp_get_thread_num()];
#pragma omp for schedule(static)
      for (std::size_t p = 0; p < n; ++p)
        for (int l = level[p]; l < n_levels; ++l)
          {
            if (grid_of_level[l] < 0)
              continue;
            const LevelGrid &grid = grids[grid_of_level[l]];
            const double reach = radius[p] + grid.largest_radius + skin;
            std::array<long, 3> low, high;
            for (int d = 0; d < 3; ++d)
              {
                low[d] = grid.coordinate(Vector(position[p] - Vector::Constant(reach)), d);
                high[d] = grid.coordinate(Vector(position[p] + Vector::Constant(reach)), d);
              }
            for (long k = low[2]; k <= high[2]; ++k)
              for (long j = low[1]; j <= high[1]; ++j)
                for (long i = low[0]; i <= high[0]; ++i)
                  {
                    const long cell = grid.cell_index(i, j, k);
                    for (auto m = grid.cell_start[cell]; m < grid.cell_start[cell + 1]; ++m)
                      {
                        const std::uint32_t q = grid.members[m];
                        if (l == level[p] && q <= p)
                          continue;
                        const double limit = radius[p] + radius[q] + skin;
                        if ((position[p] - position[q]).squaredNorm() < limit * limit)
                          found.push_back(
                              {static_cast<std::uint32_t>(std::min<std::size_t>(p, q)),
                               static_cast<std::uint32_t>(std::max<std::size_t>(p, q))});
                      }
                  }
          }
    }
    std::size_t total = 0;
    for (const auto &found : found_by_thread)
      total += found.size();
    pairs.reserve(total);
    for (const auto &found : found_by_thread)
      pairs.insert(pairs.end(), found.begin(), found.end());
    std::sort(pairs.begin(), pairs.end());
    return pairs;
  }

  PeriodicPairs find_pairs_within_periodic(const std::vector<Vector> &position,
                                           const std::vector<double> &radius, double skin,
                                           double period)
  {
    const std::size_t n = position.size();
    const double reach = 2 * (n ? *std::max_element(radius.begin(), radius.end()) : 0.0) + skin;
    if (!(period > 2 * reach))
      throw std::invalid_argument("the axial period " + std::to_string(period) +
                                  " m is not above twice the reach of a pair, " +
                                  std::to_string(2 * reach) + " m");
    // Every particle near an end again, shifted by one period to beyond the other.
    std::vector<Vector> extended = position;
    std::vector<double> extended_radius = radius;
    std::vector<std::uint32_t> original;
    std::vector<signed char> shift;
    for (std::size_t i = 0; i < n; ++i)
      for (const signed char s : {1, -1})
        if (s * position[i].y() < -0.5 * period + reach)
          {
            extended.push_back(position[i] + Vector(0, s * period, 0));
            extended_radius.push_back(radius[i]);
            original.push_back(static_cast<std::uint32_t>(i));
            shift.push_back(s);
          }
    std::vector<std::tuple<std::uint32_t, std::uint32_t, signed char>> found;
    for (const ParticlePair &pair : find_pairs_within(extended, extended_radius, skin))
      {
        if (pair.second < n)
          found.emplace_back(pair.first, pair.second, 0);
        else if (pair.first < n)
          {
            // The first with the image of a particle shifted by s.
            const std::uint32_t i = pair.first, j = original[pair.second - n];
            const signed char s = shift[pair.second - n];
            found.emplace_back(std::min(i, j), std::max(i, j), i < j ? s : -s);
          }
        // Two ghosts: a pair already found between particles or with one ghost.
      }
    // A pair across an end can be found from either of its particles' ghosts.
    std::sort(found.begin(), found.end());
    found.erase(std::unique(found.begin(), found.end()), found.end());
    PeriodicPairs result;
    for (const auto &[first, second, image] : found)
      {
        result.pairs.push_back({first, second});
        result.image.push_back(image);
      }
    return result;
  }
} // namespace dem
