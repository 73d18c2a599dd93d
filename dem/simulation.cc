#include <dem/simulation.h>

#include <cmath>
#include <omp.h>
#include <sstream>

namespace dem
{
  namespace
  {
    /// Keeps a tangential displacement in the current tangent plane as the
    /// pair rolls: drop its normal part and restore its length.
    Vector rotate_into_tangent_plane(const Vector &history, const Vector &normal)
    {
      const double length_squared = history.squaredNorm();
      if (length_squared == 0)
        return history;
      Vector in_plane = history - history.dot(normal) * normal;
      const double in_plane_squared = in_plane.squaredNorm();
      return in_plane_squared > 0 ? Vector(in_plane * std::sqrt(length_squared / in_plane_squared))
                                  : Vector::Zero();
    }

    /// The share of its time step for which a dashpot force sample acts.
    ///
    /// The force at t_{n+1} stands for the interval t_{n+1} -+ dt/2. The
    /// dashpot force jumps to gamma |u_n| as a contact forms, a time
    /// tau = delta / |u_n| before the first sample that sees it; of the
    /// intervals of that sample and of the one before (which saw no contact),
    /// the contact has filled tau + dt/2. The first sample therefore acts for
    /// that share of dt, and every later one for all of it. Without this the
    /// impulse has an O(dt) error that depends on where in the step the
    /// contact began: up to 15 % of the restitution at 50 steps per contact
    /// for the seed's smallest, overdamped pair (zeta = 2.6).
    double onset_fraction(bool new_contact, double overlap, double normal_velocity, double dt)
    {
      const double approach = -normal_velocity * dt;
      return new_contact && approach > 0 ? std::min(overlap / approach, 1.0) + 0.5 : 1.0;
    }

    /// Calls @p body(i) for every i < n, on the OpenMP threads when
    /// @p threaded. Entering a parallel region costs tens of microseconds
    /// here, even on one thread: more than a step of a few particles.
    template <typename Body>
    void for_each_index(bool threaded, std::size_t n, Body &&body)
    {
      if (!threaded)
        {
          for (std::size_t i = 0; i < n; ++i)
            body(i);
          return;
        }
#pragma omp parallel for schedule(static)
      for (std::size_t i = 0; i < n; ++i)
        body(i);
    }

    /// The sum of @p body(i) over i < n: a count, the same whatever the threads.
    template <typename Body>
    std::size_t sum_over_indices(bool threaded, std::size_t n, Body &&body)
    {
      std::size_t sum = 0;
      if (!threaded)
        {
          for (std::size_t i = 0; i < n; ++i)
            sum += body(i);
          return sum;
        }
#pragma omp parallel for schedule(static) reduction(+ : sum)
      for (std::size_t i = 0; i < n; ++i)
        sum += body(i);
      return sum;
    }

    struct ContactForces
    {
      double normal;     ///< along the normal, on the first body
      Vector tangential; ///< on the first body
      bool sliding;
    };

    /// The force stage of one contact with relative velocity @p velocity of
    /// the first body's contact point against the second's: the normal spring
    /// f_n = k_n delta (with explicit dashpots - gamma_n u_n, clipped at 0),
    /// the tangential spring on the history xi += u_t dt (with explicit
    /// dashpots - gamma_t u_t), capped at mu f_n; at the cap xi is reset to the
    /// sliding value -f_t / k_t.
    template <DashpotIntegration integration>
    ContactForces contact_forces(const ContactLaw &law, double dt, double gamma_n, double gamma_t,
                                 bool new_contact, const Vector &normal, double overlap,
                                 const Vector &velocity, Vector &history)
    {
      const double normal_velocity = velocity.dot(normal);
      const Vector tangential_velocity = velocity - normal_velocity * normal;

      const double onset = onset_fraction(new_contact, overlap, normal_velocity, dt);
      double normal_force = law.normal_stiffness * overlap;
      if constexpr (integration == DashpotIntegration::explicit_update)
        normal_force = std::max(0.0, normal_force - onset * gamma_n * normal_velocity);

      history = rotate_into_tangent_plane(history, normal) + dt * tangential_velocity;
      Vector tangential_force = -law.tangential_stiffness * history;
      if constexpr (integration == DashpotIntegration::explicit_update)
        tangential_force -= onset * gamma_t * tangential_velocity;

      const double cap = law.friction_coefficient * normal_force;
      const bool sliding = tangential_force.squaredNorm() > cap * cap;
      if (sliding)
        {
          tangential_force *= cap / tangential_force.norm();
          history = -tangential_force / law.tangential_stiffness;
        }
      return {normal_force, tangential_force, sliding};
    }

    /// The implicit dashpot impulse of one contact on its first body over dt:
    /// the relative normal and tangential velocities decay by
    /// exp(-gamma dt / m) (m the pair's effective mass for that direction),
    /// the step's total normal impulse stays non-negative, and the total
    /// tangential force is capped by mu times the total normal force.
    Vector dashpot_impulse(const ContactLaw &law, double dt, double gamma_n, double gamma_t,
                           double normal_mass, double tangential_mass, bool new_contact,
                           const Vector &normal, double overlap, double normal_spring_force,
                           const Vector &tangential_spring_force, const Vector &velocity,
                           Vector &history, bool &sliding)
    {
      const double normal_velocity = velocity.dot(normal);
      const double damped_time = onset_fraction(new_contact, overlap, normal_velocity, dt) * dt;
      const double normal_impulse =
          std::max(normal_mass * std::expm1(-gamma_n * damped_time / normal_mass) * normal_velocity,
                   -normal_spring_force * dt);
      const double normal_force = normal_spring_force + normal_impulse / dt;

      const Vector tangential_velocity = velocity - normal_velocity * normal;
      Vector tangential_impulse = tangential_mass *
                                  std::expm1(-gamma_t * damped_time / tangential_mass) *
                                  tangential_velocity;
      Vector tangential_force = tangential_spring_force + tangential_impulse / dt;
      const double cap = law.friction_coefficient * normal_force;
      if (tangential_force.squaredNorm() > cap * cap)
        {
          tangential_force *= cap / tangential_force.norm();
          tangential_impulse = (tangential_force - tangential_spring_force) * dt;
          history = -tangential_force / law.tangential_stiffness;
          sliding = true;
        }
      return normal_impulse * normal + tangential_impulse;
    }
  } // namespace

  Simulation::Simulation(ParticleSet particles, Walls walls, const SimulationSettings &settings)
      : set(std::move(particles))
      , boundary(std::move(walls))
      , law(settings.contact)
      , integration(settings.contact.dashpot_integration)
      , gravity(settings.gravity)
      , dt(settings.time_step)
      , skin(settings.skin)
      , lost(set.size(), 0)
      , wall_slot(set.size() * wall_slots)
      , wall_state(set.size() * wall_slots)
      , wall_contact_count(set.size(), 0)
  {
    rebuild_neighbors();
    for (std::size_t i = 0; i < set.size(); ++i)
      count_lost(i);
    // Forces of the initial state, so that the first half kick has them.
    predicted_velocity = set.velocity;
    predicted_angular_velocity = set.angular_velocity;
    switch (law.damping_model)
      {
      case DampingModel::absolute:
        integration == DashpotIntegration::explicit_update
            ? compute_forces<DashpotIntegration::explicit_update, DampingModel::absolute>()
            : compute_forces<DashpotIntegration::implicit_update, DampingModel::absolute>();
        break;
      case DampingModel::restitution:
        integration == DashpotIntegration::explicit_update
            ? compute_forces<DashpotIntegration::explicit_update, DampingModel::restitution>()
            : compute_forces<DashpotIntegration::implicit_update, DampingModel::restitution>();
        break;
      }
    count_sliding();
  }

  void Simulation::step()
  {
    // The one run-time choice of the contact model per step; inside, every
    // branch on the model is resolved at compile time.
    if (law.damping_model == DampingModel::absolute)
      integration == DashpotIntegration::explicit_update
          ? advance<DashpotIntegration::explicit_update, DampingModel::absolute>()
          : advance<DashpotIntegration::implicit_update, DampingModel::absolute>();
    else
      integration == DashpotIntegration::explicit_update
          ? advance<DashpotIntegration::explicit_update, DampingModel::restitution>()
          : advance<DashpotIntegration::implicit_update, DampingModel::restitution>();
  }

  template <DashpotIntegration integration_, DampingModel damping>
  void Simulation::advance()
  {
    const std::size_t n = set.size();
    const double half_dt = 0.5 * dt;

    // v_{n+1/2} = v_n + dt/2 a_n, x_{n+1} = x_n + dt v_{n+1/2}
    for_each_index(threaded(), n, [&](std::size_t i) {
      set.velocity[i] += half_dt * set.inverse_mass[i] * set.force[i];
      set.angular_velocity[i] += half_dt * set.inverse_inertia[i] * set.torque[i];
      set.position[i] += dt * set.velocity[i];
    });
    current_time += dt;
    ++n_steps;
    boundary.set_angle(boundary.angle() + boundary.angular_velocity * dt);

    // Lists are not rebuilt from a state that has lost its numbers: the run
    // reports the blow-up at its next check.
    if (displacement_exceeds_half_skin() && non_finite_state().empty())
      rebuild_neighbors();

    // Velocities predicted to t_{n+1} for the velocity-dependent forces.
    predicted_velocity.resize(n);
    predicted_angular_velocity.resize(n);
    for_each_index(threaded(), n, [&](std::size_t i) {
      predicted_velocity[i] = set.velocity[i] + half_dt * set.inverse_mass[i] * set.force[i];
      predicted_angular_velocity[i] =
          set.angular_velocity[i] + half_dt * set.inverse_inertia[i] * set.torque[i];
    });

    compute_forces<integration_, damping>();

    // v_{n+1} = v_{n+1/2} + dt/2 a_{n+1}
    for_each_index(threaded(), n, [&](std::size_t i) {
      set.velocity[i] += half_dt * set.inverse_mass[i] * set.force[i];
      set.angular_velocity[i] += half_dt * set.inverse_inertia[i] * set.torque[i];
    });

    if constexpr (integration_ == DashpotIntegration::implicit_update)
      apply_dashpot_impulses<damping>();
    count_sliding();

    // Particles are counted every step; the rare one outside is logged in
    // index order, whatever the threads.
    const std::size_t n_outside = sum_over_indices(threaded(), n, [&](std::size_t i) {
      return std::size_t(!lost[i] && !boundary.contains(set.position[i]));
    });
    if (n_outside > 0)
      for (std::size_t i = 0; i < n; ++i)
        count_lost(i);
  }

  template <DashpotIntegration integration_, DampingModel damping>
  void Simulation::compute_forces()
  {
    const std::size_t n = set.size();
    const std::size_t n_pairs = pairs.size();
    pair_force.resize(n_pairs);
    pair_torque.resize(n_pairs);
    std::size_t n_touching_pairs = 0;
    std::size_t n_touching_walls = 0;
    // The largest overlap and its particle; ties go to the smaller index, so
    // that the result does not depend on the threads.
    struct Largest
    {
      double overlap = 0;
      std::int64_t particle = -1;
      void take(double candidate, std::int64_t i)
      {
        if (candidate > overlap || (candidate == overlap && candidate > 0 && i < particle))
          {
            overlap = candidate;
            particle = i;
          }
      }
    };
    Largest largest;

    // Run by every thread of the team, or alone (see for_each_index); the
    // counts and the largest overlap are combined once per thread.
    auto work = [&] {
      Largest local;
      std::size_t local_pairs = 0;
      std::size_t local_walls = 0;
#pragma omp for schedule(static)
      for (std::size_t c = 0; c < n_pairs; ++c)
        {
          const std::uint32_t i = pairs[c].first;
          const std::uint32_t j = pairs[c].second;
          ContactState &state = pair_state[c];
          const Vector offset = set.position[i] - set.position[j];
          const double reach = set.radius[i] + set.radius[j];
          const double inverse_mass = set.inverse_mass[i] + set.inverse_mass[j];
          if (offset.squaredNorm() >= reach * reach || inverse_mass == 0)
            {
              state.touching = false;
              pair_history[c].setZero();
              pair_force[c].setZero();
              pair_torque[c].setZero();
              continue;
            }
          const double distance = offset.norm();
          const Vector normal = offset / distance;
          const double overlap = reach - distance;
          const double lever_i = set.radius[i] - 0.5 * overlap;
          const double lever_j = set.radius[j] - 0.5 * overlap;
          const Vector velocity =
              predicted_velocity[i] - predicted_velocity[j] -
              (lever_i * predicted_angular_velocity[i] + lever_j * predicted_angular_velocity[j])
                  .cross(normal);
          const double normal_mass = 1.0 / inverse_mass;
          const bool new_contact = !state.touching;
          const ContactForces forces = contact_forces<integration_>(
              law, dt, law.normal_damping_of(normal_mass), law.tangential_damping_of(normal_mass),
              new_contact, normal, overlap, velocity, pair_history[c]);
          pair_force[c] = forces.normal * normal + forces.tangential;
          pair_torque[c] = -normal.cross(forces.tangential);
          state = {normal, forces.tangential, forces.normal, overlap, lever_i, lever_j,
                   true,   forces.sliding,    new_contact};
          ++local_pairs;
          local.take(overlap, i);
        }

        // Per particle: gravity, its pairs in pair order, then its walls.
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n; ++i)
        {
          Vector force = set.mass[i] * gravity;
          Vector torque = Vector::Zero();
          for (auto k = pairs_of_particle_start[i]; k < pairs_of_particle_start[i + 1]; ++k)
            {
              const std::uint32_t entry = pairs_of_particle[k];
              const std::uint32_t c = entry >> 1;
              if (entry & 1)
                {
                  force -= pair_force[c];
                  torque += pair_state[c].lever_second * pair_torque[c];
                }
              else
                {
                  force += pair_force[c];
                  torque += pair_state[c].lever_first * pair_torque[c];
                }
            }

          constexpr int capacity = 40;
          WallContact contacts[capacity];
          const int n_contacts = collect_wall_contacts(i, contacts, capacity);
          WallSlot *slots = &wall_slot[i * std::size_t(wall_slots)];
          WallSlot matched[wall_slots];
          int n_matched = 0;
          for (int k = 0; k < n_contacts && n_matched < wall_slots && set.inverse_mass[i] != 0; ++k)
            {
              const WallContact &contact = contacts[k];
              // The same wall, a normal within about 25 degrees: the same
              // contact, which keeps its history as it slides across facets.
              WallSlot slot{contact.wall, contact.normal, Vector::Zero()};
              bool new_contact = true;
              for (int s = 0; s < wall_slots; ++s)
                if (slots[s].wall == contact.wall && slots[s].normal.dot(contact.normal) > 0.9)
                  {
                    slot.history = slots[s].history;
                    slots[s].wall = -1;
                    new_contact = false;
                    break;
                  }

              const double lever = set.radius[i] - 0.5 * contact.overlap;
              // Both velocities at the particle's contact point, so that a bed
              // turning with the drum does not slip on its wall.
              const Vector velocity =
                  predicted_velocity[i] -
                  lever * predicted_angular_velocity[i].cross(contact.normal) -
                  boundary.velocity_at(set.position[i] - lever * contact.normal);
              const double normal_mass = set.mass[i];
              const ContactForces forces = contact_forces<integration_>(
                  law, dt, law.normal_damping_of(normal_mass),
                  law.tangential_damping_of(normal_mass), new_contact, contact.normal,
                  contact.overlap, velocity, slot.history);

              force += forces.normal * contact.normal + forces.tangential;
              torque -= lever * contact.normal.cross(forces.tangential);
              matched[n_matched] = slot;
              wall_state[i * std::size_t(wall_slots) + n_matched] = {
                  contact.normal, forces.tangential, forces.normal, contact.overlap, lever, 0.0,
                  true,           forces.sliding,    new_contact};
              ++n_matched;
              local.take(contact.overlap, static_cast<std::int64_t>(i));
            }
          for (int s = 0; s < wall_slots; ++s)
            slots[s] = s < n_matched ? matched[s] : WallSlot{};
          wall_contact_count[i] = static_cast<unsigned char>(n_matched);
          local_walls += n_matched;
          set.force[i] = force;
          set.torque[i] = torque;
        }
#pragma omp critical
      {
        largest.take(local.overlap, local.particle);
        n_touching_pairs += local_pairs;
        n_touching_walls += local_walls;
      }
    };
    if (threaded())
      {
#pragma omp parallel
        work();
      }
    else
      work();

    statistics = ContactStatistics{};
    statistics.n_particle_contacts = n_touching_pairs;
    statistics.n_wall_contacts = n_touching_walls;
    statistics.largest_overlap = largest.overlap;
    statistics.largest_overlap_particle = largest.particle;
  }

  template <DampingModel damping>
  void Simulation::apply_dashpot_impulses()
  {
    // Contact after contact (Gauss-Seidel order: pairs, then walls), each
    // impulse acting on the velocities the previous ones left.
    for (std::size_t c = 0; c < pairs.size(); ++c)
      {
        ContactState &state = pair_state[c];
        if (!state.touching)
          continue;
        const std::uint32_t i = pairs[c].first;
        const std::uint32_t j = pairs[c].second;
        const Vector &normal = state.normal;
        const Vector velocity = set.velocity[i] - set.velocity[j] -
                                (state.lever_first * set.angular_velocity[i] +
                                 state.lever_second * set.angular_velocity[j])
                                    .cross(normal);
        const double inverse_mass = set.inverse_mass[i] + set.inverse_mass[j];
        const double normal_mass = 1.0 / inverse_mass;
        const double tangential_mass =
            1.0 / (inverse_mass + state.lever_first * state.lever_first * set.inverse_inertia[i] +
                   state.lever_second * state.lever_second * set.inverse_inertia[j]);
        const Vector impulse = dashpot_impulse(
            law, dt, law.normal_damping_of(normal_mass), law.tangential_damping_of(normal_mass),
            normal_mass, tangential_mass, state.new_contact, normal, state.overlap,
            state.normal_spring_force, state.tangential_spring_force, velocity, pair_history[c],
            state.sliding);
        const Vector angular = -normal.cross(impulse);
        set.velocity[i] += set.inverse_mass[i] * impulse;
        set.velocity[j] -= set.inverse_mass[j] * impulse;
        set.angular_velocity[i] += state.lever_first * set.inverse_inertia[i] * angular;
        set.angular_velocity[j] += state.lever_second * set.inverse_inertia[j] * angular;
      }

    for (std::size_t i = 0; i < set.size(); ++i)
      for (int k = 0; k < wall_contact_count[i]; ++k)
        {
          ContactState &state = wall_state[i * std::size_t(wall_slots) + k];
          const Vector velocity =
              set.velocity[i] - state.lever_first * set.angular_velocity[i].cross(state.normal) -
              boundary.velocity_at(set.position[i] - state.lever_first * state.normal);
          const double normal_mass = set.mass[i];
          const double tangential_mass =
              1.0 / (set.inverse_mass[i] +
                     state.lever_first * state.lever_first * set.inverse_inertia[i]);
          Vector &history = wall_slot[i * std::size_t(wall_slots) + k].history;
          const Vector impulse = dashpot_impulse(
              law, dt, law.normal_damping_of(normal_mass), law.tangential_damping_of(normal_mass),
              normal_mass, tangential_mass, state.new_contact, state.normal, state.overlap,
              state.normal_spring_force, state.tangential_spring_force, velocity, history,
              state.sliding);
          set.velocity[i] += set.inverse_mass[i] * impulse;
          set.angular_velocity[i] -=
              state.lever_first * set.inverse_inertia[i] * state.normal.cross(impulse);
        }
  }

  void Simulation::count_sliding()
  {
    // After the dashpot impulses, which can bring a contact to the cap too.
    std::size_t n_sliding = sum_over_indices(threaded(), pairs.size(), [&](std::size_t c) {
      return std::size_t(pair_state[c].touching && pair_state[c].sliding);
    });
    for (std::size_t i = 0; i < set.size(); ++i)
      for (int k = 0; k < wall_contact_count[i]; ++k)
        n_sliding += wall_state[i * std::size_t(wall_slots) + k].sliding;
    statistics.n_sliding = n_sliding;
  }

  int Simulation::collect_wall_contacts(std::size_t i, WallContact *contacts, int capacity) const
  {
    int n = 0;
    auto add = [&](const WallContact &contact) {
      if (n < capacity)
        contacts[n++] = contact;
    };
    const Vector &x = set.position[i];
    const double r = set.radius[i];
    for (std::size_t p = 0; p < boundary.planes.size(); ++p)
      if (auto contact = boundary.planes[p].contact(x, r, static_cast<int>(p)))
        add(*contact);
    if (boundary.cylinder)
      if (auto contact = boundary.cylinder->contact(x, r, boundary.cylinder_index()))
        add(*contact);
    if (boundary.mesh)
      {
        const std::uint32_t begin = mesh_candidate_start[i];
        const int n_candidates = static_cast<int>(mesh_candidate_start[i + 1] - begin);
        boundary.mesh->for_each_contact(
            boundary.to_drum_frame(x), r, mesh_candidates.data() + begin, n_candidates,
            [&](const Vector &point, const Vector &normal, double overlap) {
              add({boundary.to_lab_frame(normal), overlap, boundary.to_lab_frame(point),
                   boundary.mesh_index()});
            });
      }
    return n;
  }

  void Simulation::count_lost(std::size_t i)
  {
    if (lost[i] || boundary.contains(set.position[i]))
      return;
    lost[i] = 1;
    if (n_lost++ == 0)
      first_lost = static_cast<std::int64_t>(i);
  }

  bool Simulation::displacement_exceeds_half_skin() const
  {
    const double limit = 0.25 * skin * skin;
    return sum_over_indices(threaded(), set.size(), [&](std::size_t i) {
             return std::size_t((set.position[i] - position_at_rebuild[i]).squaredNorm() > limit ||
                                (boundary.mesh && (boundary.to_drum_frame(set.position[i]) -
                                                   drum_position_at_rebuild[i])
                                                          .squaredNorm() > limit));
           }) > 0;
  }

  void Simulation::rebuild_neighbors()
  {
    // Carry each pair's history over to the new list (both lists are sorted).
    std::vector<ParticlePair> found = find_pairs_within(set.position, set.radius, skin);
    std::vector<Vector> history(found.size(), Vector::Zero());
    std::vector<ContactState> state(found.size(), ContactState{});
    std::size_t old = 0;
    for (std::size_t c = 0; c < found.size(); ++c)
      {
        while (old < pairs.size() && pairs[old] < found[c])
          ++old;
        if (old < pairs.size() && pairs[old] == found[c])
          {
            history[c] = pair_history[old];
            state[c] = pair_state[old];
          }
      }
    pairs = std::move(found);
    pair_history = std::move(history);
    pair_state = std::move(state);
    index_pairs_by_particle();

    position_at_rebuild = set.position;
    if (boundary.mesh)
      {
        // Each thread collects the candidates of a contiguous block of
        // particles; the blocks are joined in particle order.
        const std::size_t n = set.size();
        drum_position_at_rebuild.resize(n);
        std::vector<std::uint32_t> count(n);
        std::vector<std::vector<int>> found_by_thread(omp_get_max_threads());
#pragma omp parallel if (threaded())
        {
          std::vector<int> &found = found_by_thread[omp_get_thread_num()];
          found.clear();
#pragma omp for schedule(static)
          for (std::size_t i = 0; i < n; ++i)
            {
              drum_position_at_rebuild[i] = boundary.to_drum_frame(set.position[i]);
              const std::size_t before = found.size();
              boundary.mesh->find_candidates(drum_position_at_rebuild[i], set.radius[i] + skin,
                                             found);
              count[i] = static_cast<std::uint32_t>(found.size() - before);
            }
        }
        mesh_candidate_start.assign(n + 1, 0);
        for (std::size_t i = 0; i < n; ++i)
          mesh_candidate_start[i + 1] = mesh_candidate_start[i] + count[i];
        mesh_candidates.clear();
        for (const auto &found : found_by_thread)
          mesh_candidates.insert(mesh_candidates.end(), found.begin(), found.end());
      }
    ++n_rebuilds;
  }

  void Simulation::index_pairs_by_particle()
  {
    pairs_of_particle_start.assign(set.size() + 1, 0);
    for (const auto &pair : pairs)
      {
        ++pairs_of_particle_start[pair.first + 1];
        ++pairs_of_particle_start[pair.second + 1];
      }
    for (std::size_t i = 0; i < set.size(); ++i)
      pairs_of_particle_start[i + 1] += pairs_of_particle_start[i];
    pairs_of_particle.resize(2 * pairs.size());
    std::vector<std::uint32_t> fill(pairs_of_particle_start.begin(),
                                    pairs_of_particle_start.end() - 1);
    for (std::uint32_t c = 0; c < pairs.size(); ++c)
      {
        pairs_of_particle[fill[pairs[c].first]++] = 2 * c;
        pairs_of_particle[fill[pairs[c].second]++] = 2 * c + 1;
      }
  }

  Energy Simulation::energy() const
  {
    Energy energy;
    for (std::size_t i = 0; i < set.size(); ++i)
      {
        if (set.inverse_mass[i] == 0)
          continue;
        energy.translational += 0.5 * set.mass[i] * set.velocity[i].squaredNorm();
        energy.rotational += 0.5 * set.angular_velocity[i].squaredNorm() / set.inverse_inertia[i];
        energy.gravitational -= set.mass[i] * gravity.dot(set.position[i]);
      }
    auto add_springs = [&](const ContactState &state, const Vector &history) {
      if (!state.touching)
        return;
      energy.normal_spring += 0.5 * law.normal_stiffness * state.overlap * state.overlap;
      energy.tangential_spring += 0.5 * law.tangential_stiffness * history.squaredNorm();
    };
    for (std::size_t c = 0; c < pairs.size(); ++c)
      add_springs(pair_state[c], pair_history[c]);
    for (std::size_t i = 0; i < set.size(); ++i)
      for (int k = 0; k < wall_contact_count[i]; ++k)
        add_springs(wall_state[i * std::size_t(wall_slots) + k],
                    wall_slot[i * std::size_t(wall_slots) + k].history);
    return energy;
  }

  std::string Simulation::non_finite_state() const
  {
    for (std::size_t i = 0; i < set.size(); ++i)
      if (!set.position[i].allFinite() || !set.velocity[i].allFinite() ||
          !set.angular_velocity[i].allFinite())
        {
          std::ostringstream text;
          text << "particle " << i << " (radius " << set.radius[i] << " m) has position ("
               << set.position[i].transpose() << "), velocity (" << set.velocity[i].transpose()
               << ")";
          return text.str();
        }
    return "";
  }
} // namespace dem
