// The cost of coarse-graining one snapshot of the seed's drum
// (docs/coarse_graining.md, "Cost"): 50,000 particles of the alpha = 5
// sample placed in the drum as run_case places them, on the cross-section's
// 200 x 200 grid, the particle fields and the contact stress timed
// separately, medians of repeated runs at 1 and 2 OpenMP threads.
//
// The contacts are 3 per particle (1.5e5, as many as a settled bed holds),
// drawn from the particle pairs whose gap is below 0.45 d_min (the placement
// leaves the particles apart), with forces of random size along and across
// each branch: the cost depends on their number and the branch lengths, not
// on the forces.
//
// Usage: coarse_graining_speed [N_PARTICLES [REPEATS]]

#include <coupling/coarse_graining.h>

#include <dem/drum_setup.h>
#include <dem/neighbor_search.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <random>
#include <string>

#include <omp.h>

namespace
{
  double median_seconds(int repeats, const std::function<void()> &work)
  {
    std::vector<double> seconds;
    for (int r = 0; r < repeats; ++r)
      {
        const auto start = std::chrono::steady_clock::now();
        work();
        seconds.push_back(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      }
    std::sort(seconds.begin(), seconds.end());
    return seconds[seconds.size() / 2];
  }
} // namespace

int main(int argc, char **argv)
{
  const int n_particles = argc > 1 ? std::stoi(argv[1]) : 50000;
  const int repeats = argc > 2 ? std::stoi(argv[2]) : 5;

  dem::SampleParameters sample;
  sample.n_particles = n_particles;
  sample.size_ratio = 5;
  dem::DrumParameters drum;
  std::mt19937_64 random(1);
  const dem::SampleSizes sizes = dem::sample_sizes(sample, random);
  const dem::DrumGeometry geometry = dem::drum_geometry(sample, drum);
  const dem::ParticleSet particles =
      dem::fill_drum(sizes, geometry, 0.5 * geometry.diameter, 3500, random);

  coupling::ParticleSnapshot snapshot;
  snapshot.position = particles.position;
  snapshot.velocity = particles.velocity;
  snapshot.radius = particles.radius;
  snapshot.mass = particles.mass;
  snapshot.size_class.assign(particles.size_class.begin(), particles.size_class.end());
  snapshot.n_classes = static_cast<int>(sample.n_size_classes);
  std::uniform_real_distribution<double> unit(-1, 1);
  auto pairs =
      dem::find_pairs_within(particles.position, particles.radius, 0.45 * sample.minimum_diameter);
  std::shuffle(pairs.begin(), pairs.end(), random);
  pairs.resize(std::min(pairs.size(), 3 * particles.size()));
  for (const auto &pair : pairs)
    {
      const Eigen::Vector3d branch =
          particles.position[pair.first] - particles.position[pair.second];
      const Eigen::Vector3d force =
          1e-6 * (1 + unit(random)) * branch.normalized() +
          1e-7 * Eigen::Vector3d(unit(random), unit(random), unit(random));
      snapshot.contacts.push_back(
          {pair.first, pair.second,
           0.5 * (particles.position[pair.first] + particles.position[pair.second]), force});
    }

  const double radius = 0.5 * geometry.diameter;
  coupling::Grid grid;
  grid.coordinates = coupling::Coordinates::cross_section;
  grid.n = {200, 200};
  grid.spacing = 2 * radius / 199;
  grid.origin = {-radius, -radius};
  coupling::CoarseGrainingSettings settings;
  settings.width = snapshot.mean_diameter();
  settings.slab_half_length = 0.5 * geometry.length;

  std::printf("# %zu particles, %zu contacts, drum %.3f mm, w = %.1f um (volume-weighted mean d), "
              "grid 200 x 200, spacing %.2f um = w/%.1f, %d repeats\n",
              snapshot.position.size(), snapshot.contacts.size(), geometry.diameter * 1e3,
              settings.width * 1e6, grid.spacing * 1e6, settings.width / grid.spacing, repeats);
  std::printf("| threads | particle fields [s] | contact stress [s] |\n| --- | --- | --- |\n");
  for (const int threads : {1, 2})
    {
      omp_set_num_threads(threads);
      coupling::CoarseGrainedFields fields;
      const double particle_seconds = median_seconds(
          repeats, [&] { fields = coupling::coarse_grain(snapshot, grid, settings, false); });
      const double contact_seconds = median_seconds(
          repeats, [&] { coupling::add_contact_stress(snapshot, settings, fields); });
      std::printf("| %d | %.3f | %.3f |\n", threads, particle_seconds, contact_seconds);
    }
  return 0;
}
