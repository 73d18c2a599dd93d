#pragma once

#include <dem/particle_set.h>

#include <cstdint>
#include <vector>

namespace dem
{
  /// A pair of particles, first < second.
  struct ParticlePair
  {
    std::uint32_t first;
    std::uint32_t second;

    bool operator<(const ParticlePair &other) const
    {
      return first != other.first ? first < other.first : second < other.second;
    }
    bool operator==(const ParticlePair &other) const
    {
      return first == other.first && second == other.second;
    }
  };

  /// Every pair whose surfaces are closer than @p skin, sorted.
  ///
  /// A single grid with cells sized by the largest particle would make every
  /// small particle scan many neighbours at a size ratio of 5. Instead each
  /// particle sits in the grid of its level (radii within a factor 2 share a
  /// level, cells of 2 r_max(level) + skin), and searches the grids of its own
  /// and of larger levels only, over the box that can hold a partner; each
  /// pair is thus found once, from its smaller member, in about 27 cells
  /// (Ogarko & Luding, Comput. Phys. Commun. 183 (2012) 931).
  std::vector<ParticlePair> find_pairs_within(const std::vector<Vector> &position,
                                              const std::vector<double> &radius, double skin);

  /// The pairs of find_pairs_within in a domain periodic along y, the
  /// positions wrapped into [-period/2, period/2): image[c] = s says that the
  /// image of pairs[c].second at s period e_y is the partner of pairs[c].first.
  struct PeriodicPairs
  {
    std::vector<ParticlePair> pairs;
    std::vector<signed char> image;
  };

  /// Found with ghost copies of the particles within 2 r_max + skin of either
  /// end; the period must exceed twice that, so that no pair has two images
  /// (throws std::invalid_argument otherwise).
  PeriodicPairs find_pairs_within_periodic(const std::vector<Vector> &position,
                                           const std::vector<double> &radius, double skin,
                                           double period);
} // namespace dem
