#pragma once

#include <base/hdf5_file.h>
#include <base/physical_constants.h>
#include <dem/contact_law.h>
#include <dem/neighbor_search.h>
#include <dem/particle_set.h>
#include <dem/walls.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace dem
{
  /// What a Simulation needs besides its particles and walls.
  struct SimulationSettings
  {
    double time_step;
    ContactParameters contact;
    Vector gravity = Vector(0, 0, -base::standard_gravity);
    double skin; ///< Verlet skin [m]: pairs closer than this are tracked between rebuilds
    /// [m] > 0: the domain is periodic along y with this period, the
    /// positions wrapped into [-period/2, period/2) at each rebuild of the
    /// neighbour lists; 0: not periodic.
    double axial_period = 0;
  };

  /// Energies of the particle system [J].
  struct Energy
  {
    double translational = 0;
    double rotational = 0;
    double gravitational = 0; ///< -m g . x, zero at the origin
    double normal_spring = 0;
    double tangential_spring = 0;

    double kinetic() const { return translational + rotational; }
    double total() const
    {
      return translational + rotational + gravitational + normal_spring + tangential_spring;
    }
  };

  /// The contacts of the last force evaluation.
  struct ContactStatistics
  {
    std::size_t n_particle_contacts = 0;
    std::size_t n_wall_contacts = 0;
    std::size_t n_sliding = 0;  ///< contacts at the Coulomb cap
    double largest_overlap = 0; ///< [m]
    std::int64_t largest_overlap_particle = -1;
  };

  /// The DEM engine: spheres, their contacts with each other and with the
  /// walls, and the time integration.
  ///
  /// One step (dt) is a velocity-Verlet step whose forces are evaluated with
  /// positions and velocities at the same time level: the velocity is
  /// predicted to the full step (v_{n+1/2} + dt/2 a_n) before the
  /// velocity-dependent tangential history and dashpots are evaluated (the
  /// synchronised Verlet of Vyas et al., Comput. Phys. Commun. 310 (2025)
  /// 109524; plain velocity Verlet traps small grains between large ones).
  ///
  /// With implicit dashpots the forces hold the springs only; the dashpots are
  /// then applied contact after contact as impulses that scale each pair's
  /// relative normal and tangential velocity by exp(-gamma dt / m_eff), the
  /// exact solution of the dashpot alone. Each such impulse conserves momentum
  /// and removes kinetic energy, so their sequence is stable for any dt and any
  /// number of contacts per particle. The Signorini clip (the total normal
  /// impulse of a step is never attractive) and the Coulomb cap (on the total
  /// tangential force, spring and dashpot) are applied to the impulses.
  class Simulation
  {
  public:
    Simulation(ParticleSet particles, Walls walls, const SimulationSettings &settings);

    /// Advances one time step.
    void step();

    ParticleSet &particles() { return set; }
    const ParticleSet &particles() const { return set; }
    Walls &walls() { return boundary; }
    const Walls &walls() const { return boundary; }

    double time() const { return current_time; }
    std::int64_t step_count() const { return n_steps; }
    std::int64_t n_neighbor_rebuilds() const { return n_rebuilds; }
    std::size_t n_tracked_pairs() const { return pairs.size(); }

    Energy energy() const;
    const ContactStatistics &contact_statistics() const { return statistics; }

    /// The largest overlap of any force evaluation since the last call, its
    /// particle and step; the count starts again from zero. The blow-up check
    /// and the run's report read it: an overlap sampled at output steps only
    /// misses the deepest ones in between.
    struct PeakOverlap
    {
      double overlap = 0; ///< [m]
      std::int64_t particle = -1;
      std::int64_t step = 0;
    };
    PeakOverlap take_peak_overlap()
    {
      const PeakOverlap result = peak;
      peak = PeakOverlap{};
      return result;
    }

    /// Particle contacts of the last force evaluation between two particles
    /// for which @p in_region holds, and how many of them slide.
    struct RegionContacts
    {
      std::size_t n_contacts = 0;
      std::size_t n_sliding = 0;
    };
    template <typename Predicate>
    RegionContacts contacts_where(Predicate &&in_region) const
    {
      RegionContacts result;
      for (std::size_t c = 0; c < pairs.size(); ++c)
        if ((pair_flags[c] & touching_flag) && in_region(pairs[c].first) &&
            in_region(pairs[c].second))
          {
            ++result.n_contacts;
            result.n_sliding += (pair_flags[c] & sliding_flag) != 0;
          }
      return result;
    }

    /// A contact of the last step: the force on particle i from particle j
    /// (j = -1: a wall) and the contact point. The force is that of the step
    /// as a whole: the springs (and explicit dashpots) at its end plus, with
    /// implicit dashpots, the dashpot impulses of the step over dt.
    struct ContactRecord
    {
      std::uint32_t i;
      std::int32_t j;
      Vector point;
      Vector force;
      /// From the centre of j (of its periodic image that touches i), or
      /// from the wall's contact point, to the centre of i: the branch
      /// vector of the contact stress, which positions alone do not give
      /// across the ends of a periodic axis.
      Vector branch;
    };

    /// Records the implicit dashpot impulses of the following steps, which
    /// contacts() needs; off by default, since most steps are not sampled.
    void record_contact_forces(bool on) { recording = on; }

    /// The contacts of the last step, pairs in pair order, then walls by
    /// particle. Throws std::logic_error when the implicit dashpot impulses of
    /// that step were not recorded, or no step has run since a checkpoint was
    /// restored.
    std::vector<ContactRecord> contacts() const;

    /// Particles whose centre has left the walls, counted every step.
    std::int64_t n_lost_particles() const { return n_lost; }
    /// The first lost particle, -1 if none.
    std::int64_t first_lost_particle() const { return first_lost; }

    /// An empty string if every position and velocity is finite, else the
    /// first particle that is not, with its state.
    std::string non_finite_state() const;

    /// Writes everything the next steps depend on under @p group: the
    /// particles (with the forces of the last evaluation, which the next half
    /// kick uses), time, step, the drum's angle and rate, the neighbour lists
    /// with their reference positions, every contact's history and state, and
    /// the lost-particle count; so that restoring it and stepping on gives the
    /// same numbers, bit for bit, as never having stopped.
    void write_checkpoint(base::Hdf5Writer &file, const std::string &group) const;

    /// Replaces the state of this simulation, built with the same walls and
    /// settings, by the one in @p group. Throws std::runtime_error if the
    /// checkpoint does not fit (another particle count, a missing dataset).
    void read_checkpoint(const base::Hdf5Reader &file, const std::string &group);

  private:
    /// Calls @p work(integration, law) with this run's dashpot integration
    /// (a std::integral_constant) and law type (ContactLaw::dispatch).
    template <typename Work>
    void with_integrator(Work &&work);

    template <DashpotIntegration integration, typename Law>
    void advance();

    /// The forces and torques at the new positions and predicted velocities;
    /// with @p finish_step also the second half kick.
    template <DashpotIntegration integration, typename Law>
    void compute_forces(bool finish_step);

    /// The loads of particle @p i's touching pairs, in pair order, added to
    /// @p force and @p torque; returns how many there are.
    [[gnu::always_inline]] unsigned add_pair_loads(std::size_t i, Vector &force,
                                                   Vector &torque) const;

    /// The forces of particle @p i's @p n_contacts wall contacts, each
    /// matched to its slot (its history), added to @p force and @p torque;
    /// its slots and wall states rewritten. Returns how many it kept (at
    /// most wall_slots); adds those sliding to @p sliding and gives their
    /// largest overlap in @p deepest.
    template <DashpotIntegration integration, typename Law>
    int wall_forces(std::size_t i, const WallContact *contacts, int n_contacts,
                    const std::vector<Vector> &contact_velocity,
                    const std::vector<Vector> &contact_angular_velocity, Vector &force,
                    Vector &torque, std::size_t &sliding, double &deepest);

    template <typename Law>
    void apply_dashpot_impulses();

    /// The law of a contact between particles @p i and @p j at @p overlap.
    template <typename Law>
    [[gnu::always_inline]] ContactCoefficients pair_law(std::size_t i, std::size_t j,
                                                        double reduced_mass, double overlap) const
    {
      return Law::at(law.pair<Law::class_pairs>(set.size_class[i], set.size_class[j]), reduced_mass,
                     {set.radius[i], set.radius[j]}, overlap);
    }
    /// The law of a contact of particle @p i with a wall at @p overlap.
    template <typename Law>
    [[gnu::always_inline]] ContactCoefficients wall_law(std::size_t i, double overlap) const
    {
      return Law::at(law.wall<Law::class_pairs>(set.size_class[i]), set.mass[i],
                     {set.radius[i], 0.0}, overlap);
    }

    /// Whether the particle loops run on OpenMP threads: below 1,000
    /// particles a step is too short for a parallel region to pay.
    bool threaded() const { return set.size() >= 1000; }

    void rebuild_neighbors();
    [[gnu::always_inline]] bool displacement_exceeds_half_skin(std::size_t i) const;
    /// The contacts of particle @p i with the walls, at most @p capacity.
    int collect_wall_contacts(std::size_t i, WallContact *contacts, int capacity) const;
    void count_lost(std::size_t i);

    ParticleSet set;
    Walls boundary;
    ContactLaw law;
    DashpotIntegration integration;
    Vector gravity;
    double dt;
    double skin;

    double current_time = 0;
    std::int64_t n_steps = 0;
    std::int64_t n_rebuilds = 0;
    std::int64_t n_lost = 0;
    std::int64_t first_lost = -1;
    std::vector<unsigned char> lost;

    // Particle pairs within the skin, and per pair its tangential history and
    // the contact state of the last force evaluation. What else the implicit
    // dashpots need of a contact (normal, overlap, spring forces) follows
    // from the positions, which do not change between the two stages.
    std::vector<ParticlePair> pairs;
    // With an axial period, the image of each pair's second particle that
    // touches the first, in periods along y (0 without).
    double axial_period;
    std::vector<signed char> pair_image;
    /// x_first - x_second of pair @p c, through the periodic image where
    /// @p periodic. The hot loops choose it at compile time: the image's
    /// shift costs a walled drum, which has none, a third of its speed (the
    /// offset goes through memory, whose store-to-load forwarding stalls).
    template <bool periodic = true, typename First, typename Second>
    Vector pair_offset(std::size_t c, const First &first, const Second &second) const
    {
      Vector offset = first - second;
      if constexpr (periodic)
        offset[1] -= axial_period * pair_image[c];
      return offset;
    }
    std::vector<Vector> pair_history;
    static constexpr unsigned char touching_flag = 1;
    static constexpr unsigned char sliding_flag = 2;
    static constexpr unsigned char new_contact_flag = 4; ///< formed since the last evaluation
    std::vector<unsigned char> pair_flags;

    // The contact state of a wall contact of the last force evaluation (its
    // spring forces follow from the overlap and the slot's history).
    struct ContactState
    {
      Vector normal = Vector::Zero();
      double overlap = 0;
      double lever = 0;              ///< centre of the particle to the contact point
      Vector force = Vector::Zero(); ///< on the particle: springs, and explicit dashpots
      bool sliding = false;
      bool new_contact = false; ///< formed since the last force evaluation
    };

    // Wall contacts: up to wall_slots per particle, each with its history,
    // matched from step to step by wall and normal direction.
    static constexpr int wall_slots = 4;
    struct WallSlot
    {
      int wall = -1;
      Vector normal = Vector::Zero();
      Vector history = Vector::Zero();
      bool sliding = false; ///< at the Coulomb cap at the last step
    };
    std::vector<WallSlot> wall_slot;
    // The wall contacts of the last force evaluation: up to wall_slots per
    // particle, in the slots' order.
    std::vector<ContactState> wall_state;
    std::vector<unsigned char> wall_contact_count;
    /// Each particle's contacts (pairs and walls) at the last force evaluation.
    std::vector<unsigned char> contact_count;

    // Per touching pair, the force on its first particle and the torque
    // direction -n x f_t with each particle's lever, in one cache line,
    // gathered per particle through pairs_of_particle in pair order: the sums
    // come in the same order whatever the number of threads.
    struct alignas(64) PairLoad
    {
      Vector force;
      Vector torque_direction;
      double lever_first;
      double lever_second;
    };
    std::vector<PairLoad> pair_load;
    std::vector<std::uint32_t> pairs_of_particle_start;
    std::vector<std::uint32_t> pairs_of_particle; ///< 2 c + 1 if the particle is the pair's second
    void index_pairs_by_particle();

    // The order of the implicit dashpot stage. Columns of width 2 r_max +
    // skin or more (no more than a few per particle) in x and y, at the last
    // rebuild's positions, hold a pair's two
    // particles in the same or adjacent columns; a pair belongs to the lower
    // corner of its two columns and touches only the 2 x 2 columns from
    // there. In each of four phases (column x and y even or odd) the columns
    // of the phase therefore share no particle and run in parallel, each
    // Gauss-Seidel in pair order: the same sequence of impulses on each
    // particle whatever the threads. Systems too small for threads keep the
    // plain pair order (one column).
    std::vector<std::uint32_t> impulse_pairs;           ///< pair indices by phase, column, pair
    std::vector<std::uint32_t> impulse_column_start;    ///< CSR of columns into impulse_pairs
    std::array<std::uint32_t, 5> impulse_phase_start{}; ///< columns of each phase
    void order_impulses();

    // Mesh triangles near each particle (CSR), and the positions at the last rebuild.
    std::vector<std::uint32_t> mesh_candidate_start;
    std::vector<int> mesh_candidates;
    std::vector<Vector> position_at_rebuild;
    std::vector<Vector> drum_position_at_rebuild;

    std::vector<Vector> predicted_velocity;
    std::vector<Vector> predicted_angular_velocity;
    // Each particle's position and radius in one 32-byte block, which the
    // pair loop reads for both particles of every pair within the skin;
    // refreshed from the particle set as the positions move.
    std::vector<Eigen::Vector4d> sphere;
    // The implicit dashpot impulses of the last step, per pair and per wall
    // slot, kept while recording (see contacts()).
    bool recording = false;
    bool impulses_recorded = false;
    bool contacts_current = false; ///< pair_load and wall_state hold this state's contacts
    std::vector<Vector> pair_impulse;
    std::vector<Vector> wall_impulse;
    void refresh_sphere(std::size_t i) { sphere[i] << set.position[i], set.radius[i]; }
    ContactStatistics statistics;
    PeakOverlap peak;
  };
} // namespace dem
