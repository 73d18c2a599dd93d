// Contact detection: the multi-level neighbour search against brute force,
// and triangle-mesh walls (one contact per surface, continuous forces).

#include <dem/neighbor_search.h>
#include <dem/simulation.h>
#include <dem/walls.h>

#include <gtest/gtest.h>

#include <omp.h>

#include <array>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <random>

TEST(NeighborSearch, FindsExactlyTheBruteForcePairsAtSizeRatioFive)
{
  for (unsigned seed : {1u, 2u, 3u})
    {
      std::mt19937_64 random(seed);
      std::uniform_real_distribution<double> unit(0, 1);
      const double d_min = 10e-6, skin = 3e-6;
      std::vector<dem::Vector> position;
      std::vector<double> radius;
      for (int i = 0; i < 3000; ++i)
        {
          // Equal volume per class: most particles small, as in the seed's samples.
          const double d = d_min / std::sqrt(1 - unit(random) * (1 - 1 / 25.0));
          radius.push_back(0.5 * d);
          position.emplace_back(unit(random) * 6e-4, unit(random) * 3e-4, unit(random) * 3e-4);
        }
      std::vector<dem::ParticlePair> brute_force;
      for (std::uint32_t i = 0; i < position.size(); ++i)
        for (std::uint32_t j = i + 1; j < position.size(); ++j)
          {
            const double reach = radius[i] + radius[j] + skin;
            if ((position[i] - position[j]).squaredNorm() < reach * reach)
              brute_force.push_back({i, j});
          }
      EXPECT_GT(brute_force.size(), 1000u);
      // The search splits the particles between the threads: any count
      // gives the same list.
      const int threads = omp_get_max_threads();
      for (int n_threads : {1, 2, 3})
        {
          omp_set_num_threads(n_threads);
          EXPECT_EQ(dem::find_pairs_within(position, radius, skin), brute_force)
              << "seed " << seed << ", " << n_threads << " threads";
        }
      omp_set_num_threads(threads);
    }
}

TEST(TriangleMesh, CandidatesAreExactlyTheTrianglesWithinReachInAscendingOrder)
{
  // A closed drum (shell and end-cap fans): the cell index must give what a
  // loop over every triangle gives, near the shell, the caps and the axis.
  const dem::TriangleMesh mesh = dem::TriangleMesh::drum(4e-4, 3e-4, 96, true);
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> unit(-1, 1), share(0, 1);
  std::size_t n_found = 0;
  for (int sample = 0; sample < 3000; ++sample)
    {
      const dem::Vector x(4.2e-4 * unit(random), 1.7e-4 * unit(random), 4.2e-4 * unit(random));
      const double reach = 5e-6 + 3e-5 * share(random);
      std::vector<int> brute_force;
      for (std::size_t t = 0; t < mesh.n_triangles(); ++t)
        if ((x - mesh.closest_point(x, static_cast<int>(t))).squaredNorm() < reach * reach)
          brute_force.push_back(static_cast<int>(t));
      std::vector<int> found{-1}; // appended to what the list held
      mesh.find_candidates(x, reach, found);
      ASSERT_EQ(found.front(), -1);
      EXPECT_EQ(std::vector<int>(found.begin() + 1, found.end()), brute_force)
          << "at (" << x.transpose() << "), reach " << reach;
      n_found += brute_force.size();
    }
  EXPECT_GT(n_found, 500u);
}

TEST(NeighborSearch, PeriodicPairsAreTheBruteForcePairsOfTheNearestImage)
{
  const double d_min = 10e-6, skin = 3e-6, period = 3e-4;
  std::mt19937_64 random(4);
  std::uniform_real_distribution<double> unit(0, 1);
  std::vector<dem::Vector> position;
  std::vector<double> radius;
  for (int i = 0; i < 3000; ++i)
    {
      const double d = d_min / std::sqrt(1 - unit(random) * (1 - 1 / 25.0));
      radius.push_back(0.5 * d);
      position.emplace_back(unit(random) * 6e-4, (unit(random) - 0.5) * period,
                            unit(random) * 3e-4);
    }
  std::vector<dem::ParticlePair> brute_force;
  std::vector<signed char> brute_force_image;
  for (std::uint32_t i = 0; i < position.size(); ++i)
    for (std::uint32_t j = i + 1; j < position.size(); ++j)
      {
        // The image of j nearest i: no other can touch it at this period.
        const auto image =
            static_cast<signed char>(std::lround((position[i].y() - position[j].y()) / period));
        const double reach = radius[i] + radius[j] + skin;
        if ((position[i] - position[j] - dem::Vector(0, image * period, 0)).squaredNorm() <
            reach * reach)
          {
            brute_force.push_back({i, j});
            brute_force_image.push_back(image);
          }
      }
  const auto found = dem::find_pairs_within_periodic(position, radius, skin, period);
  const auto across = std::count_if(brute_force_image.begin(), brute_force_image.end(),
                                    [](signed char s) { return s != 0; });
  EXPECT_GT(across, 50) << "pairs across the ends";
  EXPECT_EQ(found.pairs, brute_force);
  EXPECT_EQ(found.image, brute_force_image);
  // A period that would let a pair meet two images is refused.
  EXPECT_THROW(dem::find_pairs_within_periodic(position, radius, skin, 1e-4),
               std::invalid_argument);
}

TEST(NeighborSearch, ACollisionAcrossThePeriodicEndsIsTheCollisionInTheMiddle)
{
  // Two 10 um spheres 12 um apart, closing at 0.1 m/s: once across the ends
  // of a 100 um period, once in the middle without one.
  auto collide = [](double period) {
    const double y = period > 0 ? 0.5 * period - 6e-6 : -6e-6;
    dem::ParticleSet two;
    two.add(dem::Vector(0, y, 0), 5e-6, 3500);
    two.add(dem::Vector(0, period > 0 ? -y : 6e-6, 0), 5e-6, 3500);
    two.velocity[0] = dem::Vector(0, 0.05, 0);
    two.velocity[1] = dem::Vector(0, -0.05, 0);
    dem::SimulationSettings settings;
    settings.time_step = 1e-8;
    settings.contact.normal_stiffness = 100;
    settings.contact.tangential_stiffness = 80;
    settings.contact.normal_damping = 5e-6;
    settings.contact.tangential_damping = 5e-6;
    settings.gravity = dem::Vector::Zero();
    settings.skin = 3e-6;
    settings.axial_period = period;
    dem::Simulation simulation(std::move(two), dem::Walls{}, settings);
    for (int s = 0; s < 4000; ++s)
      simulation.step();
    return simulation.particles().velocity;
  };
  const auto across = collide(1e-4), middle = collide(0);
  EXPECT_LT(middle[0].y(), 0) << "they bounced";
  for (int i = 0; i < 2; ++i)
    EXPECT_LT((across[i] - middle[i]).norm(), 1e-9 * middle[i].norm()) << "particle " << i;
}

namespace
{
  /// A flat plate z = 0 of 2 n^2 triangles over [-a, a]^2; every square is
  /// cut along the same diagonal, so inner vertices are shared by six triangles.
  dem::TriangleMesh plate(int n, double a)
  {
    std::vector<dem::Vector> vertices;
    std::vector<std::array<int, 3>> triangles;
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        vertices.emplace_back(-a + 2 * a * i / n, -a + 2 * a * j / n, 0);
    auto index = [n](int i, int j) { return j * (n + 1) + i; };
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        {
          triangles.push_back({index(i, j), index(i + 1, j), index(i + 1, j + 1)});
          triangles.push_back({index(i, j), index(i + 1, j + 1), index(i, j + 1)});
        }
    return dem::TriangleMesh(std::move(vertices), std::move(triangles));
  }

  /// The summed spring force k delta n of all contacts of a sphere with a mesh.
  dem::Vector mesh_force(const dem::TriangleMesh &mesh, const dem::Vector &x, double radius,
                         int *n_contacts = nullptr)
  {
    std::vector<int> all(mesh.n_triangles());
    std::iota(all.begin(), all.end(), 0);
    dem::Vector force = dem::Vector::Zero();
    int count = 0;
    mesh.for_each_contact(x, radius, all.data(), static_cast<int>(all.size()),
                          [&](const dem::Vector &, const dem::Vector &normal, double overlap) {
                            force += 100.0 * overlap * normal;
                            ++count;
                          });
    if (n_contacts)
      *n_contacts = count;
    return force;
  }
} // namespace

TEST(TriangleMesh, SphereRestingOnAPlateHasTheOverlapMgOverKOnFaceEdgeAndVertex)
{
  const double diameter = 50e-6, r = 0.5 * diameter, density = 3500;
  const double cell = 20e-6; // triangles smaller than the sphere
  for (const dem::Vector &spot : {dem::Vector(cell / 3, 2 * cell / 3, 0), // a face
                                  dem::Vector(cell / 2, cell / 2, 0),     // a diagonal edge
                                  dem::Vector(cell / 2, 0, 0),            // an axis-parallel edge
                                  dem::Vector(0, 0, 0)})                  // a vertex of six
    {
      dem::ParticleSet particles;
      particles.add(spot + dem::Vector(0, 0, r), r, density);
      dem::Walls walls;
      walls.mesh = plate(10, 5 * cell);
      dem::SimulationSettings settings;
      settings.time_step = 2e-8;
      settings.skin = 0.3 * diameter;
      dem::Simulation simulation(std::move(particles), std::move(walls), settings);
      while (simulation.time() < 2e-3)
        simulation.step();
      const auto &p = simulation.particles();
      const double expected = p.mass[0] * 9.81 / 100.0;
      EXPECT_NEAR(r - p.position[0].z(), expected, 1e-6 * expected) << spot.transpose();
      EXPECT_NEAR((p.position[0] - spot).head<2>().norm(), 0.0, 1e-6 * expected);
      EXPECT_EQ(simulation.contact_statistics().n_wall_contacts, 1u);
    }
}

TEST(TriangleMesh, ForceOnAPlateIsTheSameWhereverTheSphereSits)
{
  const double r = 25e-6, height = 0.8 * r;
  const dem::TriangleMesh mesh = plate(8, 80e-6);
  for (int k = 0; k <= 2000; ++k)
    {
      const dem::Vector x(-40e-6 + 80e-6 * k / 2000, -13e-6 + 31e-6 * k / 2000, height);
      int n_contacts = 0;
      const dem::Vector force = mesh_force(mesh, x, r, &n_contacts);
      ASSERT_EQ(n_contacts, 1) << x.transpose();
      EXPECT_NEAR(force.z(), 100.0 * (r - height), 1e-12 * 100.0 * r) << x.transpose();
      EXPECT_NEAR(force.head<2>().norm(), 0.0, 1e-12 * 100.0 * r) << x.transpose();
    }
}

TEST(TriangleMesh, ForceMagnitudeIsContinuousAcrossFacetsOfACurvedShell)
{
  // A sphere slides along the inside (concave facets) and the outside (convex
  // edges) of a 24-segment shell, keeping its distance to the axis; each step
  // moves it by 1/400 of a facet. A doubled or dropped contact would jump by
  // the whole force.
  const double radius = 1e-3, r = 50e-6;
  const dem::TriangleMesh shell = dem::TriangleMesh::drum(radius, 1e-3, 24, false);
  for (double from_axis : {radius - 0.8 * r, radius + 0.8 * r})
    {
      double previous = -1, smallest = INFINITY;
      for (int k = 0; k <= 2000; ++k)
        {
          const double angle = 2 * M_PI / 24 * (-1.0 + 2.5 * k / 2000);
          const dem::Vector x(from_axis * std::cos(angle), 0.1e-3, from_axis * std::sin(angle));
          const double magnitude = mesh_force(shell, x, r).norm();
          if (previous >= 0)
            {
              EXPECT_LT(std::abs(magnitude - previous), 0.01 * previous) << "angle " << angle;
            }
          previous = magnitude;
          smallest = std::min(smallest, magnitude);
        }
      EXPECT_GT(smallest, 0.0); // never lost while crossing an edge
    }
}

TEST(TriangleMesh, ADrumsMeshPushesOnlyTowardsTheInside)
{
  // A sphere touching a 24-segment shell from the inside is pushed towards
  // the axis, and one whose centre lies outside, within its radius of the
  // shell, gets no force from it, whichever way the triangles are wound; a
  // two-sided mesh pushed it outwards. The end caps push towards the middle.
  const double radius = 1e-3, r = 50e-6;
  dem::TriangleMesh drum = dem::TriangleMesh::drum(radius, 1e-3, 24, true);
  std::vector<std::array<int, 3>> reversed = drum.triangle_vertices();
  for (auto &triangle : reversed)
    std::swap(triangle[1], triangle[2]);
  dem::TriangleMesh rewound(drum.vertex_positions(), reversed);
  const dem::Vector outside(0.3 * r + radius, 0.1e-3, 0);
  EXPECT_GT(mesh_force(drum, outside, r).x(), 0.0) << "two-sided: pushed further out";
  for (dem::TriangleMesh *mesh : {&drum, &rewound})
    {
      mesh->face_the_axis();
      EXPECT_TRUE(mesh->is_one_sided());
      const dem::Vector inside(radius - 0.7 * r, 0.1e-3, 0);
      // (At a vertex of the 24-gon: the overlap of its two facets' chords,
      // 2 % more than against the circle.)
      const dem::Vector pushed = mesh_force(*mesh, inside, r);
      EXPECT_NEAR(pushed.x(), -100.0 * 0.3 * r, 0.03 * 100.0 * 0.3 * r) << "towards the axis";
      EXPECT_NEAR(pushed.z(), 0.0, 1e-9 * 100.0 * r);
      int n_contacts = -1;
      EXPECT_EQ(mesh_force(*mesh, outside, r, &n_contacts).norm(), 0.0);
      EXPECT_EQ(n_contacts, 0);
      const dem::Vector near_cap(0.2e-3, 0.5e-3 - 0.7 * r, 0);
      EXPECT_NEAR(mesh_force(*mesh, near_cap, r).y(), -100.0 * 0.3 * r, 1e-9 * 100.0 * r);
    }
}

TEST(TriangleMesh, ASphereDrivenThroughTheShellIsNotPushedOutAndCountsAsLost)
{
  // A 10 um sphere flies at 2 m/s radially out of a 1 mm drum's mesh (no
  // gravity), 1 um short of the shell, 8 um a step: after one step its centre
  // is 2 um behind the shell, the sphere still overlapping it by 3 um. A
  // two-sided mesh then pushed it further out (at the seed's stiffness by
  // hundreds of m/s); the one-sided one exerts nothing, so it leaves at its
  // speed, and the run counts it as lost.
  const double radius = 1e-3, r = 5e-6;
  dem::ParticleSet particles;
  particles.add(dem::Vector(radius - r - 1e-6, 0, 0), r, 3500);
  particles.velocity[0] = dem::Vector(2.0, 0, 0);
  dem::Walls walls;
  walls.mesh = dem::TriangleMesh::drum(radius, 1e-3, 24, true);
  walls.mesh->face_the_axis();
  walls.containment_radius = radius;
  walls.containment_half_length = 0.5e-3;
  dem::SimulationSettings settings;
  settings.time_step = 4e-6;
  settings.gravity = dem::Vector::Zero();
  settings.skin = 3e-6;
  dem::Simulation simulation(std::move(particles), std::move(walls), settings);
  for (int step = 0; step < 20; ++step)
    simulation.step();
  const dem::ParticleSet &after = simulation.particles();
  EXPECT_GT(after.position[0].x(), radius + r) << "it crossed the shell";
  EXPECT_LE(after.velocity[0].x(), 2.0 * (1 + 1e-12)) << "pushed out";
  EXPECT_EQ(simulation.n_lost_particles(), 1);
}

TEST(TriangleMesh, ReadsAsciiStlWeldingSharedVerticesAndRefusesBadFiles)
{
  const auto file = std::filesystem::temp_directory_path() / "drum_test_square.stl";
  auto write = [&](const std::string &text) { std::ofstream(file) << text; };
  const std::string facet_a = " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n"
                              "   vertex 1e-3 0 0\n   vertex 1e-3 1e-3 0\n  endloop\n endfacet\n";
  const std::string facet_b = " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n"
                              "   vertex 1e-3 1e-3 0\n   vertex 0 1e-3 0\n  endloop\n endfacet\n";
  write("solid square\n" + facet_a + facet_b + "endsolid square\n");
  const dem::TriangleMesh square = dem::TriangleMesh::read_stl(file);
  EXPECT_EQ(square.n_triangles(), 2u);
  EXPECT_EQ(square.vertex_positions().size(), 4u); // the shared diagonal is welded

  write("solid broken\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n"
        "   vertex 1 0 0\n  endloop\n endfacet\nendsolid broken\n");
  EXPECT_THROW(dem::TriangleMesh::read_stl(file), base::InputError);
  write("solid empty\nendsolid empty\n");
  EXPECT_THROW(dem::TriangleMesh::read_stl(file), base::InputError);
  EXPECT_THROW(dem::TriangleMesh::read_stl(file.string() + ".missing"), base::InputError);
}

TEST(TriangleMesh, SphereRollingAcrossManyTrianglesKeepsItsHistoryAndRollsWithoutSlip)
{
  // The incline of the rolling test as a plate of 2 x 24^2 triangles of 3 um,
  // smaller than the sphere: it crosses a dozen of them. Were the tangential
  // history lost from one triangle to the next, the contact would slip at
  // each crossing: without a spring that remembers, the contact point creeps
  // at f_t / (k_t dt), 2 % of the rolling speed here. No tangential dashpot:
  // it would hold the contact alone.
  const double angle = 20 * M_PI / 180, diameter = 50e-6, r = 0.5 * diameter;
  const dem::Vector normal(std::sin(angle), 0, std::cos(angle));
  const dem::Vector downslope(std::cos(angle), 0, -std::sin(angle));
  const dem::TriangleMesh flat = plate(24, 36e-6);
  std::vector<dem::Vector> vertices;
  for (const auto &v : flat.vertex_positions())
    vertices.push_back(dem::Walls::rotate(v + dem::Vector(30e-6, 0, 0), angle));
  std::vector<std::array<int, 3>> triangles;
  for (int j = 0; j < 24; ++j)
    for (int i = 0; i < 24; ++i)
      {
        const int a = j * 25 + i;
        triangles.push_back({a, a + 1, a + 26});
        triangles.push_back({a, a + 26, a + 25});
      }

  auto acceleration = [&](bool meshed) {
    dem::ParticleSet particles;
    particles.add(r * normal, r, 3500);
    dem::Walls walls;
    if (meshed)
      walls.mesh = dem::TriangleMesh(vertices, triangles);
    else
      walls.planes.push_back({dem::Vector::Zero(), normal});
    dem::SimulationSettings settings;
    settings.time_step = 2e-8;
    settings.skin = 0.3 * diameter;
    settings.contact.tangential_damping = 0;
    dem::Simulation simulation(std::move(particles), std::move(walls), settings);
    auto speed_at = [&](double time) {
      while (simulation.time() < time - 1e-12)
        simulation.step();
      return simulation.particles().velocity[0].dot(downslope);
    };
    const double early = speed_at(1e-3);
    const double late = speed_at(3e-3);
    const auto &p = simulation.particles();
    EXPECT_GT(p.position[0].dot(downslope), 10e-6); // a dozen triangles
    EXPECT_EQ(simulation.n_lost_particles(), 0);
    const dem::Vector slip = p.velocity[0] + p.angular_velocity[0].cross(-r * normal);
    EXPECT_LT(slip.norm(), 1e-3 * late) << (meshed ? "mesh" : "plane");
    return (late - early) / 2e-3;
  };
  const double on_plane = acceleration(false);
  const double on_mesh = acceleration(true);
  EXPECT_NEAR(on_mesh, 5.0 / 7.0 * 9.81 * std::sin(angle), 0.01 * on_plane);
  EXPECT_NEAR(on_mesh, on_plane, 1e-3 * on_plane);
}

TEST(NeighborSearch, PairHistorySurvivesEveryRebuild)
{
  // A sphere of 20 um with its spin locked rests on a fixed one of 50 um,
  // 20 degrees from its top (tan 20 = 0.36 < mu): only the tangential spring
  // holds it (no tangential dashpot). A third sphere far away flies at 1 m/s
  // and forces a rebuild of the lists every 300 steps. Were the history lost
  // at a rebuild, the resting sphere would slip each time and creep down.
  const double big = 25e-6, small = 10e-6, angle = 20 * M_PI / 180;
  const double reach = big + small - 2.2e-12; // the overlap m g cos(20) / k_n, about
  dem::ParticleSet particles;
  particles.add(dem::Vector::Zero(), big, 3500);
  particles.freeze(0);
  particles.add(reach * dem::Vector(std::sin(angle), 0, std::cos(angle)), small, 3500);
  particles.inverse_inertia[1] = 0;
  particles.add(dem::Vector(1e-3, 0, 0), small, 3500);
  particles.velocity[2] = dem::Vector(0, 1.0, 0);
  dem::SimulationSettings settings;
  settings.time_step = 1e-8;
  settings.skin = 0.3 * 2 * small;
  settings.contact.tangential_damping = 0;
  dem::Simulation simulation(std::move(particles), dem::Walls{}, settings);

  for (int s = 0; s < 50000; ++s) // 0.5 ms: the normal oscillation damps out
    simulation.step();
  const dem::Vector settled = simulation.particles().position[1];
  const auto rebuilds_before = simulation.n_neighbor_rebuilds();
  for (int s = 0; s < 150000; ++s)
    simulation.step();
  EXPECT_GE(simulation.n_neighbor_rebuilds() - rebuilds_before, 400);
  EXPECT_LT((simulation.particles().position[1] - settled).norm(), 1e-4 * small);
  EXPECT_EQ(simulation.contact_statistics().n_sliding, 0u);
}
