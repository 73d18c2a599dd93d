#include <dem/simulation.h>

#include <dem/contact_history.h>

#include <algorithm>
#include <cmath>
#include <omp.h>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace dem
{
  namespace
  {
    /// How a contact's first force sample accounts for the part of a step
    /// before the contact formed.
    ///
    /// A contact seen for the first time formed tau = delta / |u_n| (at most
    /// dt) before the sample. The springs hold the displacements since then:
    /// the overlap delta = |u_n| tau, and the tangential history u_t tau, one
    /// rule for both. The dashpot force jumps to gamma |u| as the contact
    /// forms, and the sample at t_{n+1} stands for the interval t_{n+1} -+ dt/2,
    /// of which the contact (with the interval before, which saw no contact)
    /// has filled tau + dt/2: that sample's dashpot acts for that share of dt,
    /// every later one for all of it. Without it the impulse has an O(dt) error
    /// that depends on where in the step the contact began: up to 15 % of the
    /// restitution at 50 steps per contact for the seed's smallest, overdamped
    /// pair (zeta = 2.6).
    struct Onset
    {
      double history_time;     ///< [s] the time over which u_t adds to the history
      double dashpot_fraction; ///< the share of dt for which the dashpots act

      [[gnu::always_inline]] Onset(bool new_contact, double overlap, double normal_velocity,
                                   double dt)
      {
        const double approach = -normal_velocity * dt;
        const double formed = new_contact && approach > 0 ? std::min(overlap / approach, 1.0) : 1.0;
        history_time = formed * dt;
        dashpot_fraction = new_contact && approach > 0 ? formed + 0.5 : 1.0;
      }
    };

    /// The largest overlap and its particle; ties go to the smaller index, so
    /// that the result does not depend on the threads.
    struct LargestOverlap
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

    /// Runs @p work on every thread of an OpenMP team, whose loops share
    /// their iterations through orphaned `omp for`, or alone when not
    /// @p threaded: entering a parallel region costs tens of microseconds
    /// here, even for a team of one, more than a step of a few particles.
    template <typename Work>
    void run_in_team(bool threaded, Work &&work)
    {
      if (threaded)
        {
#pragma omp parallel
          work();
        }
      else
        work();
    }

    /// gamma_n dt / m* up to which the implicit stage gives the law's Coulomb
    /// cap on the whole normal force, dashpot included (the smallest pair of
    /// the seed, zeta = 2.61, reaches 2.2 at 7.5 steps per contact, the
    /// presets' resolution, where the whole cap is what gives its tangential
    /// restitution: 0.03 against 0.5 off with the springs' share alone).
    /// Beyond it, where a step is a third of a contact or more, the cap holds
    /// the spring's share alone: with the whole cap a packed 12-contact
    /// cluster at the seed's dt (5.4, beyond its spring limits) blows up; with
    /// the spring's share it stays bounded.
    constexpr double resolved_dashpot = 3.0;

    /// a += s b, component by component (the same operations as Eigen's):
    /// in the per-particle gather GCC's heuristics left Eigen's scaled
    /// accumulation out of line, a call per contact that cost 5 % of a step
    /// after an unrelated change to a header.
    [[gnu::always_inline]] inline void add_scaled(Vector &a, double s, const Vector &b)
    {
      a.x() += s * b.x();
      a.y() += s * b.y();
      a.z() += s * b.z();
    }

    /// Whether a step of @p dt resolves the normal dashpot of a contact of
    /// effective mass @p normal_mass (resolved_dashpot).
    [[gnu::always_inline]] inline bool dashpot_resolved(double gamma_n, double dt,
                                                        double normal_mass)
    {
      return gamma_n * dt <= resolved_dashpot * normal_mass;
    }

    /// The change of a contact's relative velocity that its dashpot makes over
    /// a step, the decay rate gamma / m times dt being @p z: u' the velocity
    /// after the step's kicks (@p kicked), and @p kick = dt a their part, a
    /// the relative acceleration of all forces at the step's positions. The
    /// exact solution of u' = a - (gamma / m) u over the step, with the
    /// velocities of the drift at the half steps (the engine stores
    /// v_{n+1/2} - dt a / 2): u_{n+1/2} = e^{-z} u_{n-1/2} + phi(z) dt a,
    /// phi(z) = (1 - e^{-z}) / z, so that a contact whose dashpot the step
    /// does not resolve still creeps at its spring force over gamma (the
    /// decay alone stops it within a step and lets the next spring kick move
    /// it, a creep z / 2 times too fast).
    template <typename Velocity>
    [[gnu::always_inline]] inline Velocity dashpot_velocity_change(double z, const Velocity &kicked,
                                                                   const Velocity &kick)
    {
      const double decay = std::expm1(-z); // e^{-z} - 1
      // phi(z) - (1 + e^{-z}) / 2, -z^2 / 12 for small z
      const double kick_share = z > 1e-4 ? -decay / z - 1 - 0.5 * decay : -z * z / 12;
      return decay * kicked + kick_share * kick;
    }

    /// The overlap q(t) and its rate q'(t) of a linear spring-dashpot contact
    /// that formed at t = 0 with q = 0 and q' = 1, alone: the solution of
    /// q'' = -omega^2 q - 2 beta q' (beta = gamma / (2 m), omega^2 = k / m).
    struct OnsetFlow
    {
      double overlap;
      double rate;
    };
    inline OnsetFlow onset_flow(double beta, double omega_squared, double t)
    {
      const double discriminant = beta * beta - omega_squared;
      if (discriminant > 1e-9 * omega_squared)
        {
          // Overdamped: the two decaying exponentials, without overflow.
          const double root = std::sqrt(discriminant);
          const double slow = std::exp((root - beta) * t), fast = std::exp(-(root + beta) * t);
          return {(slow - fast) / (2 * root),
                  ((root - beta) * slow + (root + beta) * fast) / (2 * root)};
        }
      const double decay = std::exp(-beta * t);
      if (discriminant < -1e-9 * omega_squared)
        {
          const double frequency = std::sqrt(-discriminant);
          const double sine = std::sin(frequency * t) / frequency;
          return {decay * sine, decay * (std::cos(frequency * t) - beta * sine)};
        }
      return {decay * t, decay * (1 - beta * t)};
    }

    /// A new contact's tangential motion over its first step in closed form,
    /// the pair alone under the other forces' constant relative tangential
    /// acceleration @p others, the normal motion the linear law's solution
    /// from the approach @p approach at the onset (onset_flow). The law slides
    /// from the onset where gamma_t |u_t| > mu gamma_n u_n (the dashpots'
    /// forces at the onset, the springs unloaded); sliding, the history
    /// follows the cap, k_t xi = mu f_n(t) along the motion, and the friction
    /// mu f_n(t) brakes the motion until it stops (the stick of the law's
    /// continuous limit); then the stuck spring-dashpot takes it on from that
    /// loaded spring. Where the step does not resolve the dashpots this first
    /// fraction of a step decides the rebound: the spring loaded by the
    /// dashpot-dominated normal force drives the reversal.
    struct TangentialOnset
    {
      bool exact = false;   ///< false: slides again after sticking, left to the step rule
      bool sliding = false; ///< at the sample
      Vector history = Vector::Zero();        ///< xi at the sample, tau after the onset
      Vector drift_velocity = Vector::Zero(); ///< u_t at tau + dt / 2
    };
    inline TangentialOnset tangential_onset(const ContactCoefficients &law, double dt,
                                            double normal_mass, double tangential_mass,
                                            double approach, double tau,
                                            const Vector &onset_velocity, const Vector &others)
    {
      const double mu = law.friction_coefficient;
      const double gamma_n = law.normal_damping;
      const double gamma_t = law.tangential_damping;
      const double beta_n = 0.5 * gamma_n / normal_mass;
      const double omega_n_squared = law.normal_stiffness / normal_mass;
      const double beta_t = 0.5 * gamma_t / tangential_mass;
      const double omega_t_squared = law.tangential_stiffness / tangential_mass;
      auto normal_force = [&](double t) {
        const OnsetFlow flow = onset_flow(beta_n, omega_n_squared, t);
        return approach * (law.normal_stiffness * flow.overlap + gamma_n * flow.rate);
      };
      // The normal impulse since the onset, m* (u_n(0) - u_n(t)).
      auto normal_impulse = [&](double t) {
        return normal_mass * approach * (1 - onset_flow(beta_n, omega_n_squared, t).rate);
      };
      const double speed = onset_velocity.norm();
      const Vector direction = speed > 0 ? Vector(onset_velocity / speed) : Vector::Zero();
      auto sliding_velocity = [&](double t) -> Vector {
        return onset_velocity + t * others - mu * normal_impulse(t) / tangential_mass * direction;
      };
      const double end = tau + 0.5 * dt;
      double stick = 0;
      const bool slides_at_onset = gamma_t * speed > mu * gamma_n * approach;
      if (slides_at_onset)
        {
          if (sliding_velocity(end).dot(direction) > 0)
            stick = end;
          else
            {
              double low = 0, high = end;
              for (int k = 0; k < 24; ++k)
                {
                  const double middle = 0.5 * (low + high);
                  (sliding_velocity(middle).dot(direction) > 0 ? low : high) = middle;
                }
              stick = high;
            }
        }
      // Stuck from `stick` on: x'' + 2 beta_t x' + omega_t^2 x = others, the
      // response to the initial displacement being q' + 2 beta_t q.
      const Vector spring_start =
          slides_at_onset ? Vector(mu * normal_force(stick) / law.tangential_stiffness * direction)
                          : Vector::Zero();
      const Vector rest = others / omega_t_squared;
      const Vector velocity_start = slides_at_onset ? sliding_velocity(stick) : onset_velocity;
      auto stuck = [&](double t, Vector &history, Vector &velocity) {
        const OnsetFlow flow = onset_flow(beta_t, omega_t_squared, t - stick);
        history = (spring_start - rest) * (flow.rate + 2 * beta_t * flow.overlap) +
                  velocity_start * flow.overlap + rest;
        velocity =
            -omega_t_squared * (spring_start - rest) * flow.overlap + velocity_start * flow.rate;
      };
      // The history at the sample is the one from which the next force
      // stage's drift, xi += dt u_t(tau + dt / 2), reaches the law's xi at
      // tau + dt.
      TangentialOnset result;
      auto state_at = [&](double t, Vector &history, Vector &velocity) {
        if (t < stick)
          {
            history = mu * normal_force(t) / law.tangential_stiffness * direction;
            velocity = sliding_velocity(t);
          }
        else
          stuck(t, history, velocity);
      };
      Vector history_at_sample, velocity_at_sample;
      state_at(tau, history_at_sample, velocity_at_sample);
      if (tau >= stick)
        {
          const Vector trial =
              law.tangential_stiffness * history_at_sample + gamma_t * velocity_at_sample;
          const double cap = mu * normal_force(tau);
          if (trial.squaredNorm() > (1 + 1e-9) * cap * cap)
            return result; // slides again by the sample: the step rule's
        }
      Vector history_next, unused;
      state_at(end, unused, result.drift_velocity);
      state_at(tau + dt, history_next, unused);
      result.history = history_next - dt * result.drift_velocity;
      result.sliding = stick >= end;
      result.exact = true;
      return result;
    }

    struct ContactForces
    {
      double normal;     ///< along the normal, on the first body
      Vector tangential; ///< on the first body
      bool sliding;
    };

    /// The force stage of one contact with relative velocity @p velocity of
    /// the first body's contact point against the second's: the normal spring
    /// f_n = k_n delta and the tangential spring on the history xi += u_t dt.
    /// With explicit dashpots also - gamma_n u_n (f_n clipped at 0) and
    /// - gamma_t u_t, and the Coulomb cap mu f_n, at which xi is reset to the
    /// sliding value -f_t / k_t.
    ///
    /// With implicit dashpots the springs alone. Where the step resolves the
    /// normal dashpot (resolved_dashpot), no Coulomb test: the law caps f_t
    /// at mu times the whole f_n, dashpot included, which the dashpot stage
    /// knows, and a cap on the springs' shares alone would be another law (at
    /// the seed's smallest pair's damping, a tangential restitution of 0.008
    /// instead of the law's 0.52 at 30 degrees from the normal). The
    /// tangential spring that the half kicks apply is clipped at
    /// c = mu (k_n delta + gamma_n |u_n|), a bound on the law's cap, where the
    /// contact slid at the last step (the history's growth since is what the
    /// cap takes away: a frictionless contact kicks with no tangential spring),
    /// and at c + gamma_t |u_t|, above which the law's total slides, where it
    /// stuck (a spring that its dashpot holds back as it unloads must kick
    /// whole). The history is the dashpot stage's to reset. Where the
    /// step does not resolve the dashpot, the spring is capped at
    /// mu k_n delta and its history reset here.
    template <DashpotIntegration integration>
    [[gnu::always_inline]] inline ContactForces
    contact_forces(const ContactCoefficients &law, double dt, double normal_mass, bool new_contact,
                   bool was_sliding, const Vector &normal, double overlap, const Vector &velocity,
                   const Vector &frame_rotation, Vector &history)
    {
      const double gamma_n = law.normal_damping;
      const double gamma_t = law.tangential_damping;
      const double normal_velocity = velocity.dot(normal);
      const Vector tangential_velocity = velocity - normal_velocity * normal;

      const Onset onset(new_contact, overlap, normal_velocity, dt);
      double normal_force = law.normal_spring_force(overlap);
      history = rotate_into_tangent_plane(turned_with_frame(history, frame_rotation), normal) +
                onset.history_time * tangential_velocity;
      Vector tangential_force = -law.tangential_stiffness * history;
      if constexpr (integration == DashpotIntegration::implicit_update)
        {
          const bool resolved = dashpot_resolved(gamma_n, dt, normal_mass);
          const double cap =
              law.friction_coefficient *
              (normal_force + (resolved ? gamma_n * std::max(0.0, -normal_velocity) : 0.0));
          const double bound =
              resolved && !was_sliding ? cap + gamma_t * tangential_velocity.norm() : cap;
          const bool capped = tangential_force.squaredNorm() > bound * bound;
          if (capped)
            {
              tangential_force *= bound / tangential_force.norm();
              if (!resolved)
                history = -tangential_force / law.tangential_stiffness;
            }
          return {normal_force, tangential_force, capped && !resolved};
        }

      // The law's forces at the sample decide whether the contact slides and
      // what history a sliding contact keeps; the onset's weight of the first
      // sample's dashpots is a share of the step's impulse, not of the force.
      const double instant_normal = std::max(0.0, normal_force - gamma_n * normal_velocity);
      const Vector instant_tangential = tangential_force - gamma_t * tangential_velocity;
      normal_force =
          std::max(0.0, normal_force - onset.dashpot_fraction * gamma_n * normal_velocity);
      tangential_force -= onset.dashpot_fraction * gamma_t * tangential_velocity;
      const double instant_cap = law.friction_coefficient * instant_normal;
      const bool sliding = instant_tangential.squaredNorm() > instant_cap * instant_cap;
      if (sliding)
        history = -instant_cap / (law.tangential_stiffness * instant_tangential.norm()) *
                  instant_tangential;
      const double cap = law.friction_coefficient * normal_force;
      if (tangential_force.squaredNorm() > cap * cap)
        tangential_force *= cap / tangential_force.norm();
      return {normal_force, tangential_force, sliding};
    }

    /// The first step of a contact that formed within it, tau = delta / |u_n|
    /// before the sample (u_n the drift's approach velocity), from the linear
    /// law's exact solution for the pair alone (onset_flow): the overlap that
    /// its dashpot let through (@p overlap_correction, to be taken back by the
    /// caller), the normal impulse that makes the next drift velocity the
    /// exact one at tau + dt / 2, with the other forces' push over that time,
    /// and the tangential motion (tangential_onset). Out of line: it runs for
    /// new contacts only.
    struct ExactOnset
    {
      double normal_impulse = 0;     ///< along the normal, before the clip at - f_spring dt
      double overlap_correction = 0; ///< <= 0
      TangentialOnset tangential;    ///< tangential.exact: @p impulse is the whole impulse
      Vector impulse = Vector::Zero();
    };
    [[gnu::noinline]] ExactOnset exact_onset(const ContactCoefficients &law, double dt,
                                             double normal_mass, double tangential_mass,
                                             const Vector &normal, double overlap, double approach,
                                             double normal_spring_force,
                                             const Vector &applied_tangential_spring_force,
                                             const Vector &velocity, const Vector &acceleration)
    {
      ExactOnset result;
      const double normal_velocity = velocity.dot(normal);
      const Vector tangential_velocity = velocity - normal_velocity * normal;
      const double full_normal_acceleration = acceleration.dot(normal);
      const double tau = std::min(overlap / approach, dt);
      const double beta = 0.5 * law.normal_damping / normal_mass;
      const double omega_squared = law.normal_stiffness / normal_mass;
      result.overlap_correction =
          std::min(0.0, approach * onset_flow(beta, omega_squared, tau).overlap - overlap);
      // The other forces on the pair push it on meanwhile, undamped.
      const double others = full_normal_acceleration - normal_spring_force / normal_mass;
      result.normal_impulse =
          normal_mass *
          (-approach * onset_flow(beta, omega_squared, tau + 0.5 * dt).rate +
           others * (tau + 0.5 * dt) - 0.5 * dt * full_normal_acceleration - normal_velocity);
      const Vector full_tangential_acceleration = acceleration - full_normal_acceleration * normal;
      result.tangential = tangential_onset(
          law, dt, normal_mass, tangential_mass, approach, tau,
          tangential_velocity - 0.5 * dt * full_tangential_acceleration,
          full_tangential_acceleration - applied_tangential_spring_force / tangential_mass);
      if (result.tangential.exact)
        result.impulse =
            std::max(result.normal_impulse, -normal_spring_force * dt) * normal +
            tangential_mass * (result.tangential.drift_velocity -
                               0.5 * dt * full_tangential_acceleration - tangential_velocity);
      return result;
    }

    /// The implicit dashpot impulse of one contact on its first body over dt:
    /// the relative normal and tangential velocities decay by
    /// exp(-gamma dt / m) (m the pair's effective mass for that direction),
    /// with the creep that the relative @p acceleration of the step's forces
    /// drives against the dashpot (dashpot_velocity_change; the caller divides
    /// it among the contacts of its bodies),
    /// the step's total normal impulse stays non-negative, and the total
    /// tangential force, the spring -k_t xi with its dashpot, is capped by
    /// mu times the total normal force. The impulse makes up the difference
    /// to the spring forces that the half kicks apply, @p normal_spring_force
    /// and @p applied_tangential_spring_force.
    ///
    /// Whether a new contact starts sliding, where the step resolves its
    /// dashpot (resolved_dashpot), is the law's call, on its forces
    /// at the sample (springs and dashpots linear in u): the exact decay gives
    /// the tangential dashpot, whose effective mass is about 3.5 times smaller
    /// than the normal one's, a smaller share of its linear force than the
    /// normal one keeps (87 % against 96 % at 200 steps per contact for
    /// zeta = 2.6), and near mu = tan(angle) that alone turns a sliding impact
    /// into a sticking one. A sliding contact keeps the history of the capped
    /// total force of a whole step, without the onset's weight.
    ///
    /// A contact that formed within this step (by the drift, with a dashpot)
    /// takes its first step from the law's closed form for the pair alone:
    /// the normal motion since the onset (onset_flow: @p overlap_correction
    /// is the overlap that the dashpot did not let through, which the caller
    /// takes back where the pair has no other contact) and the tangential
    /// one (tangential_onset, with the history it leaves); the impulse makes
    /// the next drift velocities the exact ones. Where the step does not
    /// resolve the dashpots, this first fraction of a contact decides its
    /// restitution (docs/dem.md, "At the time steps in use").
    template <bool closed_form_onset>
    Vector dashpot_impulse(const ContactCoefficients &law, double dt, double normal_mass,
                           double tangential_mass, bool new_contact, const Vector &normal,
                           double overlap, const Vector &applied_tangential_spring_force,
                           const Vector &velocity, const Vector &acceleration, double creep_share,
                           Vector &history, bool &sliding, double &overlap_correction)
    {
      const double gamma_n = law.normal_damping;
      const double gamma_t = law.tangential_damping;
      const double normal_spring_force = law.normal_spring_force(overlap);
      const double normal_velocity = velocity.dot(normal);
      const Vector tangential_velocity = velocity - normal_velocity * normal;
      const double full_normal_acceleration = acceleration.dot(normal);
      const double normal_acceleration = creep_share * full_normal_acceleration;
      const Vector tangential_acceleration =
          creep_share * (acceleration - full_normal_acceleration * normal);
      // A contact that formed within this step by the drift (not one met with
      // a deeper overlap, as on a mesh facet's edge) takes its first step
      // from the law's closed form (exact_onset). Without a dashpot the
      // kicks' own onset stands, which keeps the springs' energy.
      overlap_correction = 0;
      const double approach = -(normal_velocity - 0.5 * dt * full_normal_acceleration);
      bool exact_normal = false;
      double onset_normal_impulse = 0;
      if (closed_form_onset && new_contact && approach > 0 && gamma_n > 0 && overlap > 0 &&
          overlap <= (1 + 1e-6) * approach * dt) [[unlikely]]
        {
          const ExactOnset onset_step = exact_onset(
              law, dt, normal_mass, tangential_mass, normal, overlap, approach, normal_spring_force,
              applied_tangential_spring_force, velocity, acceleration);
          overlap_correction = onset_step.overlap_correction;
          if (onset_step.tangential.exact)
            {
              history = onset_step.tangential.history;
              sliding = onset_step.tangential.sliding;
              return onset_step.impulse;
            }
          exact_normal = true;
          onset_normal_impulse = onset_step.normal_impulse;
        }
      const Vector tangential_spring_force = -law.tangential_stiffness * history;
      // The capped total forces with the dashpots acting for @p damped_time.
      auto total_forces = [&](double damped_time, double &normal_force, Vector &tangential_force) {
        const double normal_impulse = std::max(
            exact_normal
                ? onset_normal_impulse
                : normal_mass * dashpot_velocity_change(gamma_n * damped_time / normal_mass,
                                                        normal_velocity, dt * normal_acceleration),
            -normal_spring_force * dt);
        normal_force = normal_spring_force + normal_impulse / dt;
        tangential_force =
            tangential_spring_force +
            tangential_mass / dt *
                dashpot_velocity_change(gamma_t * damped_time / tangential_mass,
                                        tangential_velocity, Vector(dt * tangential_acceleration));
        const double cap = law.friction_coefficient * normal_force;
        const bool capped = tangential_force.squaredNorm() > cap * cap;
        if (capped)
          tangential_force *= cap / tangential_force.norm();
        return capped;
      };
      const Onset onset(new_contact, overlap, normal_velocity, dt);
      double normal_force;
      Vector tangential_force;
      const bool capped = total_forces(onset.dashpot_fraction * dt, normal_force, tangential_force);

      bool law_slides = false;
      if (new_contact && dashpot_resolved(gamma_n, dt, normal_mass))
        {
          const double law_cap = law.friction_coefficient *
                                 std::max(0.0, normal_spring_force - gamma_n * normal_velocity);
          law_slides = (tangential_spring_force - gamma_t * tangential_velocity).squaredNorm() >
                       law_cap * law_cap;
        }
      if (capped || law_slides)
        {
          double whole_step_normal = normal_force;
          Vector whole_step_tangential = tangential_force;
          if (onset.dashpot_fraction != 1)
            total_forces(dt, whole_step_normal, whole_step_tangential);
          const double length = whole_step_tangential.norm();
          history = length > 0 ? Vector(-law.friction_coefficient * whole_step_normal /
                                        (law.tangential_stiffness * length) * whole_step_tangential)
                               : Vector::Zero();
          sliding = true;
        }
      return (normal_force - normal_spring_force) * dt * normal +
             (tangential_force - applied_tangential_spring_force) * dt;
    }
  } // namespace

  Simulation::Simulation(ParticleSet particles, Walls walls, const SimulationSettings &settings)
      : set(std::move(particles))
      , boundary(std::move(walls))
      , law(settings.contact,
            set.size() == 0 ? 1
                            : 1 + *std::max_element(set.size_class.begin(), set.size_class.end()))
      , integration(settings.contact.dashpot_integration)
      , gravity(settings.gravity)
      , dt(settings.time_step)
      , skin(settings.skin)
      , lost(set.size(), 0)
      , axial_period(settings.axial_period)
      , wall_slot(set.size() * wall_slots)
      , wall_state(set.size() * wall_slots)
      , wall_contact_count(set.size(), 0)
      , contact_count(set.size(), 0)
  {
    rebuild_neighbors();
    for (std::size_t i = 0; i < set.size(); ++i)
      count_lost(i);
    // Forces of the initial state, so that the first half kick has them.
    predicted_velocity = set.velocity;
    predicted_angular_velocity = set.angular_velocity;
    sphere.resize(set.size());
    for (std::size_t i = 0; i < set.size(); ++i)
      refresh_sphere(i);
    with_integrator([this](auto integration_, auto law_) {
      compute_forces<decltype(integration_)::value, decltype(law_)>(false);
    });
  }

  template <typename Work>
  void Simulation::with_integrator(Work &&work)
  {
    law.dispatch([&](auto law_) {
      if (integration == DashpotIntegration::explicit_update)
        work(std::integral_constant<DashpotIntegration, DashpotIntegration::explicit_update>{},
             law_);
      else
        work(std::integral_constant<DashpotIntegration, DashpotIntegration::implicit_update>{},
             law_);
    });
  }

  void Simulation::step()
  {
    // The one run-time choice of the law and the dashpots per step; inside,
    // every branch on them is resolved at compile time.
    with_integrator([this](auto integration_, auto law_) {
      advance<decltype(integration_)::value, decltype(law_)>();
    });
  }

  inline bool Simulation::displacement_exceeds_half_skin(std::size_t i) const
  {
    const double limit = 0.25 * skin * skin;
    return (set.position[i] - position_at_rebuild[i]).squaredNorm() > limit ||
           (boundary.mesh &&
            (boundary.to_drum_frame(set.position[i]) - drum_position_at_rebuild[i]).squaredNorm() >
                limit);
  }

  template <DashpotIntegration integration_, typename Law>
  void Simulation::advance()
  {
    const std::size_t n = set.size();
    const double half_dt = 0.5 * dt;
    current_time += dt;
    ++n_steps;
    boundary.set_angle(boundary.angle() + boundary.angular_velocity * dt);

    // One pass: v_{n+1/2} = v_n + dt/2 a_n, x_{n+1} = x_n + dt v_{n+1/2},
    // the velocities for the velocity-dependent forces (explicit dashpots:
    // predicted to t_{n+1}; implicit ones take the drift's, v_{n+1/2} itself,
    // whose displacement the tangential history takes, the dashpots being the
    // implicit stage's),
    // and the checks of the new positions.
    predicted_velocity.resize(n);
    predicted_angular_velocity.resize(n);
    std::size_t n_moved_far = 0;
    std::size_t n_outside = 0;
    run_in_team(threaded(), [&] {
      std::size_t local_moved_far = 0;
      std::size_t local_outside = 0;
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n; ++i)
        {
          const Vector acceleration = set.inverse_mass[i] * set.force[i];
          const Vector angular_acceleration = set.inverse_inertia[i] * set.torque[i];
          set.velocity[i] += half_dt * acceleration;
          set.angular_velocity[i] += half_dt * angular_acceleration;
          set.position[i] += dt * set.velocity[i];
          refresh_sphere(i);
          if constexpr (integration_ == DashpotIntegration::explicit_update)
            {
              predicted_velocity[i] = set.velocity[i] + half_dt * acceleration;
              predicted_angular_velocity[i] =
                  set.angular_velocity[i] + half_dt * angular_acceleration;
            }
          local_moved_far += displacement_exceeds_half_skin(i);
          local_outside += !lost[i] && !boundary.contains(set.position[i]);
        }
#pragma omp atomic
      n_moved_far += local_moved_far;
#pragma omp atomic
      n_outside += local_outside;
    });

    // Lists are not rebuilt from a state that has lost its numbers: the run
    // reports the blow-up at its next check.
    if (n_moved_far > 0 && non_finite_state().empty())
      rebuild_neighbors();

    compute_forces<integration_, Law>(true);
    if constexpr (integration_ == DashpotIntegration::implicit_update)
      apply_dashpot_impulses<Law>();

    // The rare particle outside is logged in index order, whatever the threads.
    if (n_outside > 0)
      for (std::size_t i = 0; i < n; ++i)
        count_lost(i);
  }

  inline unsigned Simulation::add_pair_loads(std::size_t i, Vector &force, Vector &torque) const
  {
    unsigned n_touching = 0;
    for (auto k = pairs_of_particle_start[i]; k < pairs_of_particle_start[i + 1]; ++k)
      {
        const std::uint32_t entry = pairs_of_particle[k];
        const std::uint32_t c = entry >> 1;
        if (!(pair_flags[c] & touching_flag))
          continue;
        ++n_touching;
        const PairLoad &load = pair_load[c];
        if (entry & 1)
          {
            force -= load.force;
            add_scaled(torque, load.lever_second, load.torque_direction);
          }
        else
          {
            force += load.force;
            add_scaled(torque, load.lever_first, load.torque_direction);
          }
      }
    return n_touching;
  }

  template <DashpotIntegration integration_, typename Law>
  int Simulation::wall_forces(std::size_t i, const WallContact *contacts, int n_contacts,
                              const std::vector<Vector> &contact_velocity,
                              const std::vector<Vector> &contact_angular_velocity, Vector &force,
                              Vector &torque, std::size_t &sliding, double &deepest)
  {
    const double half_dt = 0.5 * dt;
    // The walls turn with the drum about +y: a wall contact's frame turns at
    // the mean of the particle's spin and the drum's.
    const Vector wall_spin(0, boundary.angular_velocity, 0);
    WallSlot *slots = &wall_slot[i * std::size_t(wall_slots)];
    WallSlot matched[wall_slots];
    int n_matched = 0;
    for (int k = 0; k < n_contacts && n_matched < wall_slots && set.inverse_mass[i] != 0; ++k)
      {
        const WallContact &contact = contacts[k];
        // The same wall, a normal within about 25 degrees: the same
        // contact, which keeps its history as it slides across facets.
        WallSlot slot{contact.wall, contact.normal, Vector::Zero(), false};
        bool new_contact = true;
        for (int s = 0; s < wall_slots; ++s)
          if (slots[s].wall == contact.wall && slots[s].normal.dot(contact.normal) > 0.9)
            {
              slot.history = slots[s].history;
              slot.sliding = slots[s].sliding;
              slots[s].wall = -1;
              new_contact = false;
              break;
            }

        const double lever = set.radius[i] - 0.5 * contact.overlap;
        // Both velocities at the particle's contact point, so that a bed
        // turning with the drum does not slip on its wall.
        const Vector velocity = contact_velocity[i] -
                                lever * contact_angular_velocity[i].cross(contact.normal) -
                                boundary.velocity_at(set.position[i] - lever * contact.normal);
        const double normal_mass = set.mass[i];
        const ContactForces forces = contact_forces<integration_>(
            wall_law<Law>(i, contact.overlap), dt, normal_mass, new_contact, slot.sliding,
            contact.normal, contact.overlap, velocity,
            Vector(half_dt * (contact_angular_velocity[i] + wall_spin)), slot.history);
        slot.sliding = forces.sliding;

        force += forces.normal * contact.normal + forces.tangential;
        torque -= lever * contact.normal.cross(forces.tangential);
        matched[n_matched] = slot;
        wall_state[i * std::size_t(wall_slots) + n_matched] = {
            contact.normal, contact.overlap,
            lever,          forces.normal * contact.normal + forces.tangential,
            forces.sliding, new_contact};
        ++n_matched;
        sliding += forces.sliding;
        deepest = std::max(deepest, contact.overlap);
      }
    for (int s = 0; s < wall_slots; ++s)
      slots[s] = s < n_matched ? matched[s] : WallSlot{};
    wall_contact_count[i] = static_cast<unsigned char>(n_matched);
    return n_matched;
  }

  template <DashpotIntegration integration_, typename Law>
  void Simulation::compute_forces(bool finish_step)
  {
    const std::size_t n = set.size();
    const std::size_t n_pairs = pairs.size();
    const double half_dt = 0.5 * dt;
    pair_load.resize(n_pairs);
    // The contacts' velocities: predicted to t_{n+1} with explicit dashpots,
    // the drift's with implicit ones (advance).
    const std::vector<Vector> &contact_velocity =
        integration_ == DashpotIntegration::explicit_update ? predicted_velocity : set.velocity;
    const std::vector<Vector> &contact_angular_velocity =
        integration_ == DashpotIntegration::explicit_update ? predicted_angular_velocity
                                                            : set.angular_velocity;
    std::size_t n_touching_pairs = 0;
    std::size_t n_touching_walls = 0;
    std::size_t n_sliding = 0;
    LargestOverlap largest;

    // The particle's new force and torque, and with finish_step the second
    // half kick, v_{n+1} = v_{n+1/2} + dt/2 a_{n+1}.
    auto finish_particle = [&](std::size_t i, const Vector &force, const Vector &torque) {
      set.force[i] = force;
      set.torque[i] = torque;
      if (finish_step)
        {
          add_scaled(set.velocity[i], half_dt * set.inverse_mass[i], force);
          add_scaled(set.angular_velocity[i], half_dt * set.inverse_inertia[i], torque);
        }
    };

    run_in_team(threaded(), [&] {
      LargestOverlap local;
      std::size_t local_pairs = 0;
      std::size_t local_walls = 0;
      std::size_t local_sliding = 0;
      // The pairs' forces, with the periodic images or without them.
      auto pair_forces = [&](auto periodic) {
#pragma omp for schedule(static)
        for (std::size_t c = 0; c < n_pairs; ++c)
          {
            const std::uint32_t i = pairs[c].first;
            const std::uint32_t j = pairs[c].second;
            const Vector offset =
                pair_offset<decltype(periodic)::value>(c, sphere[i].head<3>(), sphere[j].head<3>());
            const double reach = sphere[i][3] + sphere[j][3];
            if (offset.squaredNorm() >= reach * reach ||
                set.inverse_mass[i] + set.inverse_mass[j] == 0)
              {
                // Most pairs within the skin do not touch: leave them unwritten.
                if (pair_flags[c] != 0)
                  {
                    pair_flags[c] = 0;
                    pair_history[c].setZero();
                  }
                continue;
              }
            const double inverse_mass = set.inverse_mass[i] + set.inverse_mass[j];
            const double distance = offset.norm();
            const Vector normal = offset / distance;
            const double overlap = reach - distance;
            const double lever_i = sphere[i][3] - 0.5 * overlap;
            const double lever_j = sphere[j][3] - 0.5 * overlap;
            // A plain vector crossed (Eigen's cross of an expression stays out
            // of line in these loops).
            const Vector lever_spin =
                lever_i * contact_angular_velocity[i] + lever_j * contact_angular_velocity[j];
            const Vector velocity =
                contact_velocity[i] - contact_velocity[j] - lever_spin.cross(normal);
            const double normal_mass = 1.0 / inverse_mass;
            const bool new_contact = !(pair_flags[c] & touching_flag);
            const ContactForces forces = contact_forces<integration_>(
                pair_law<Law>(i, j, normal_mass, overlap), dt, normal_mass, new_contact,
                (pair_flags[c] & sliding_flag) != 0, normal, overlap, velocity,
                Vector(half_dt * (contact_angular_velocity[i] + contact_angular_velocity[j])),
                pair_history[c]);
            pair_load[c] = {forces.normal * normal + forces.tangential,
                            -normal.cross(forces.tangential), lever_i, lever_j};
            pair_flags[c] = touching_flag | (forces.sliding ? sliding_flag : 0) |
                            (new_contact ? new_contact_flag : 0);
            ++local_pairs;
            local_sliding += forces.sliding;
            local.take(overlap, i);
          }
      };
      if (axial_period > 0)
        pair_forces(std::true_type{});
      else
        pair_forces(std::false_type{});

        // Per particle: gravity, its pairs in pair order, then its walls.
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n; ++i)
        {
          Vector force = set.mass[i] * gravity;
          Vector torque = Vector::Zero();
          const unsigned n_touching = add_pair_loads(i, force, torque);

          constexpr int capacity = 40;
          WallContact contacts[capacity];
          const int n_contacts = collect_wall_contacts(i, contacts, capacity);
          // A particle without wall contacts now or at the last evaluation
          // (most of them) has empty slots and leaves them untouched.
          if (n_contacts == 0 && wall_contact_count[i] == 0)
            {
              contact_count[i] = static_cast<unsigned char>(std::min(n_touching, 255u));
              finish_particle(i, force, torque);
              continue;
            }
          double deepest = 0;
          const int n_matched = wall_forces<integration_, Law>(
              i, contacts, n_contacts, contact_velocity, contact_angular_velocity, force, torque,
              local_sliding, deepest);
          if (n_matched > 0)
            local.take(deepest, static_cast<std::int64_t>(i));
          contact_count[i] = static_cast<unsigned char>(std::min(n_touching + n_matched, 255u));
          local_walls += n_matched;
          finish_particle(i, force, torque);
        }
#pragma omp critical
      {
        largest.take(local.overlap, local.particle);
        n_touching_pairs += local_pairs;
        n_touching_walls += local_walls;
        n_sliding += local_sliding;
      }
    });

    contacts_current = true;
    statistics = ContactStatistics{};
    statistics.n_particle_contacts = n_touching_pairs;
    statistics.n_wall_contacts = n_touching_walls;
    statistics.n_sliding = n_sliding;
    statistics.largest_overlap = largest.overlap;
    statistics.largest_overlap_particle = largest.particle;
    if (largest.overlap > peak.overlap)
      peak = {largest.overlap, largest.particle, n_steps};
  }

  template <typename Law>
  void Simulation::apply_dashpot_impulses()
  {
    // Contact after contact (Gauss-Seidel: pairs column by column in the
    // order of order_impulses, then walls), each impulse acting on the
    // velocities the previous ones left. A contact brought to the Coulomb cap
    // here joins the sliding count.
    // applied_force: the contact's spring forces that the half kicks apply
    // (pair_load or the wall state).
    auto impulse_of = [&](const ContactCoefficients &coefficients, const Vector &normal,
                          double overlap, double normal_mass, double tangential_mass,
                          bool new_contact, const Vector &velocity, const Vector &acceleration,
                          double creep_share, const Vector &applied_force, Vector &history,
                          bool &sliding, double &overlap_correction) {
      return dashpot_impulse<Law::closed_form_onset>(
          coefficients, dt, normal_mass, tangential_mass, new_contact, normal, overlap,
          applied_force - applied_force.dot(normal) * normal, velocity, acceleration, creep_share,
          history, sliding, overlap_correction);
    };
    auto apply_to_pair = [&](std::uint32_t c, auto periodic) {
      const std::uint32_t i = pairs[c].first;
      const std::uint32_t j = pairs[c].second;
      const PairLoad &load = pair_load[c];
      const Vector offset =
          pair_offset<decltype(periodic)::value>(c, set.position[i], set.position[j]);
      const double distance = offset.norm();
      const Vector normal = offset / distance;
      const double overlap = set.radius[i] + set.radius[j] - distance;
      const Vector lever_spin =
          load.lever_first * set.angular_velocity[i] + load.lever_second * set.angular_velocity[j];
      const Vector velocity = set.velocity[i] - set.velocity[j] - lever_spin.cross(normal);
      const double inverse_mass = set.inverse_mass[i] + set.inverse_mass[j];
      const double tangential_mass =
          1.0 / (inverse_mass + load.lever_first * load.lever_first * set.inverse_inertia[i] +
                 load.lever_second * load.lever_second * set.inverse_inertia[j]);
      bool sliding = pair_flags[c] & sliding_flag;
      const bool was_sliding = sliding;
      // The relative acceleration of the contact points under all forces,
      // this contact's share of it divided by the larger contact count of
      // its bodies: each of a particle's contacts sees the same forces.
      const int sharing = std::max<int>(1, std::max(contact_count[i], contact_count[j]));
      const Vector lever_angular_acceleration =
          load.lever_first * set.inverse_inertia[i] * set.torque[i] +
          load.lever_second * set.inverse_inertia[j] * set.torque[j];
      const Vector acceleration = set.inverse_mass[i] * set.force[i] -
                                  set.inverse_mass[j] * set.force[j] -
                                  lever_angular_acceleration.cross(normal);
      double overlap_correction;
      const Vector impulse = impulse_of(
          pair_law<Law>(i, j, 1.0 / inverse_mass, overlap), normal, overlap, 1.0 / inverse_mass,
          tangential_mass, pair_flags[c] & new_contact_flag, velocity, acceleration, 1.0 / sharing,
          load.force, pair_history[c], sliding, overlap_correction);
      // The exact onset's shift only where the pair is alone, as its closed
      // form assumes (in a packed cluster beyond its spring limits, moving
      // bodies apart in the middle of their neighbours feeds the vibration).
      Vector shift_impulse = Vector::Zero();
      if (overlap_correction < 0 && sharing == 1)
        {
          // Apart along the normal, weighted by the inverse masses (the
          // centre of mass stays), and the centres' relative tangential
          // velocity scaled by distance / (distance + shift) so that the
          // pair's angular momentum stays as well.
          const double shift = -overlap_correction;
          set.position[i] += shift * normal * set.inverse_mass[i] / inverse_mass;
          set.position[j] -= shift * normal * set.inverse_mass[j] / inverse_mass;
          const Vector relative = set.velocity[i] - set.velocity[j];
          const Vector tangential_change =
              -shift / (distance + shift) * (relative - relative.dot(normal) * normal);
          shift_impulse = tangential_change / inverse_mass;
          set.velocity[i] += set.inverse_mass[i] * shift_impulse;
          set.velocity[j] -= set.inverse_mass[j] * shift_impulse;
        }
      if (sliding)
        pair_flags[c] |= sliding_flag;
      if (recording)
        pair_impulse[c] = impulse + shift_impulse;
      const Vector angular = -normal.cross(impulse);
      set.velocity[i] += set.inverse_mass[i] * impulse;
      set.velocity[j] -= set.inverse_mass[j] * impulse;
      set.angular_velocity[i] += load.lever_first * set.inverse_inertia[i] * angular;
      set.angular_velocity[j] += load.lever_second * set.inverse_inertia[j] * angular;
      return std::size_t(sliding && !was_sliding);
    };
    auto apply_to_walls = [&](std::size_t i) {
      std::size_t new_sliding = 0;
      for (int k = 0; k < wall_contact_count[i]; ++k)
        {
          ContactState &state = wall_state[i * std::size_t(wall_slots) + k];
          const Vector velocity =
              set.velocity[i] - state.lever * set.angular_velocity[i].cross(state.normal) -
              boundary.velocity_at(set.position[i] - state.lever * state.normal);
          const double tangential_mass =
              1.0 / (set.inverse_mass[i] + state.lever * state.lever * set.inverse_inertia[i]);
          const bool was_sliding = state.sliding;
          const Vector acceleration =
              set.inverse_mass[i] * set.force[i] -
              state.lever * (set.inverse_inertia[i] * set.torque[i]).cross(state.normal);
          double overlap_correction;
          const Vector impulse =
              impulse_of(wall_law<Law>(i, state.overlap), state.normal, state.overlap, set.mass[i],
                         tangential_mass, state.new_contact, velocity, acceleration,
                         1.0 / std::max<int>(1, contact_count[i]), state.force,
                         wall_slot[i * std::size_t(wall_slots) + k].history, state.sliding,
                         overlap_correction);
          if (contact_count[i] <= 1)
            set.position[i] -= overlap_correction * state.normal;
          new_sliding += state.sliding && !was_sliding;
          wall_slot[i * std::size_t(wall_slots) + k].sliding = state.sliding;
          if (recording)
            wall_impulse[i * std::size_t(wall_slots) + k] = impulse;
          set.velocity[i] += set.inverse_mass[i] * impulse;
          set.angular_velocity[i] -=
              state.lever * set.inverse_inertia[i] * state.normal.cross(impulse);
        }
      return new_sliding;
    };

    if (recording)
      {
        pair_impulse.resize(pairs.size());
        wall_impulse.resize(wall_state.size());
      }
    impulses_recorded = recording;
    std::size_t n_new_sliding = 0;
    const bool periodic = axial_period > 0;
    run_in_team(threaded(), [&] {
      std::size_t local_new_sliding = 0;
      for (int phase = 0; phase < 4; ++phase)
        {
#pragma omp for schedule(dynamic, 1)
          for (std::uint32_t column = impulse_phase_start[phase];
               column < impulse_phase_start[phase + 1]; ++column)
            for (auto k = impulse_column_start[column]; k < impulse_column_start[column + 1]; ++k)
              if (pair_flags[impulse_pairs[k]] & touching_flag)
                local_new_sliding += periodic ? apply_to_pair(impulse_pairs[k], std::true_type{})
                                              : apply_to_pair(impulse_pairs[k], std::false_type{});
        }
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < set.size(); ++i)
        local_new_sliding += apply_to_walls(i);
#pragma omp atomic
      n_new_sliding += local_new_sliding;
    });
    statistics.n_sliding += n_new_sliding;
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

  void Simulation::rebuild_neighbors()
  {
    std::vector<ParticlePair> found;
    if (axial_period > 0)
      {
        // Into one period; the displacements since the last rebuild, which
        // decide the next, start again from here.
        for (std::size_t i = 0; i < set.size(); ++i)
          {
            double &y = set.position[i][1];
            y -= axial_period * std::floor(y / axial_period + 0.5);
            if (sphere.size() == set.size())
              refresh_sphere(i);
          }
        PeriodicPairs periodic =
            find_pairs_within_periodic(set.position, set.radius, skin, axial_period);
        found = std::move(periodic.pairs);
        pair_image = std::move(periodic.image);
      }
    else
      {
        found = find_pairs_within(set.position, set.radius, skin);
        pair_image.assign(found.size(), 0);
      }
    // Carry each pair's history over to the new list (both lists are sorted).
    std::vector<Vector> history(found.size(), Vector::Zero());
    std::vector<unsigned char> flags(found.size(), 0);
    std::size_t old = 0;
    for (std::size_t c = 0; c < found.size(); ++c)
      {
        while (old < pairs.size() && pairs[old] < found[c])
          ++old;
        if (old < pairs.size() && pairs[old] == found[c])
          {
            history[c] = pair_history[old];
            flags[c] = pair_flags[old];
          }
      }
    pairs = std::move(found);
    pair_history = std::move(history);
    pair_flags = std::move(flags);
    index_pairs_by_particle();

    position_at_rebuild = set.position;
    order_impulses();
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

  void Simulation::order_impulses()
  {
    impulse_pairs.clear();
    impulse_column_start.assign(1, 0);
    impulse_phase_start.fill(0);
    if (integration != DashpotIntegration::implicit_update || pairs.empty())
      return;

    double largest_radius = 0;
    double low[2] = {INFINITY, INFINITY}, high[2] = {-INFINITY, -INFINITY};
    for (std::size_t i = 0; i < set.size(); ++i)
      {
        largest_radius = std::max(largest_radius, set.radius[i]);
        for (int d = 0; d < 2; ++d)
          {
            low[d] = std::min(low[d], position_at_rebuild[i][d]);
            high[d] = std::max(high[d], position_at_rebuild[i][d]);
          }
      }
    // Columns no narrower than a pair's reach (with a margin for the rounding
    // of the column index), and no more of them than a few per particle:
    // particles flung apart, before the blow-up is detected, must not exhaust
    // the memory, so the counts are taken in floating point first. A system
    // too small for threads (threaded()) keeps one column: plain pair order.
    double width = threaded() ? (2 * largest_radius + skin) * (1 + 1e-12) : INFINITY;
    auto columns_along = [&](int d) { return (high[d] - low[d]) / width + 1; };
    while (columns_along(0) * columns_along(1) > 8.0 * set.size() + 64)
      width *= 2;
    long n_columns[2] = {static_cast<long>(columns_along(0)), static_cast<long>(columns_along(1))};
    double column_width[2] = {width, width};
    if (axial_period > 0)
      {
        // Along the periodic axis the columns close into a ring of an even
        // number, each no narrower than a pair's reach: a pair across the
        // ends, put in the last column, then meets no other of its phase.
        long ring = std::isfinite(width) ? static_cast<long>(axial_period / width) : 1;
        ring -= ring % 2;
        n_columns[1] = std::max(ring, 1L);
        column_width[1] = axial_period / n_columns[1];
        low[1] = -0.5 * axial_period;
      }
    auto column_of = [&](std::uint32_t i, int d) {
      return std::clamp(static_cast<long>((position_at_rebuild[i][d] - low[d]) / column_width[d]),
                        0L, n_columns[d] - 1);
    };

    // Columns of each phase, numbered phase by phase.
    long n_in_phase[4][2];
    for (int phase = 0; phase < 4; ++phase)
      {
        for (int d = 0; d < 2; ++d)
          n_in_phase[phase][d] = (n_columns[d] - ((phase >> d) & 1) + 1) / 2;
        impulse_phase_start[phase + 1] =
            impulse_phase_start[phase] +
            static_cast<std::uint32_t>(n_in_phase[phase][0] * n_in_phase[phase][1]);
      }
    std::vector<std::uint32_t> column_of_pair(pairs.size());
    impulse_column_start.assign(impulse_phase_start[4] + 1, 0);
    for (std::size_t c = 0; c < pairs.size(); ++c)
      {
        long corner[2];
        for (int d = 0; d < 2; ++d)
          corner[d] = std::min(column_of(pairs[c].first, d), column_of(pairs[c].second, d));
        if (pair_image[c] != 0)
          corner[1] = n_columns[1] - 1;
        const int phase = int(corner[0] & 1) + 2 * int(corner[1] & 1);
        column_of_pair[c] =
            impulse_phase_start[phase] +
            static_cast<std::uint32_t>(corner[0] / 2 + n_in_phase[phase][0] * (corner[1] / 2));
        ++impulse_column_start[column_of_pair[c] + 1];
      }
    for (std::size_t k = 0; k + 1 < impulse_column_start.size(); ++k)
      impulse_column_start[k + 1] += impulse_column_start[k];
    impulse_pairs.resize(pairs.size());
    std::vector<std::uint32_t> fill(impulse_column_start.begin(), impulse_column_start.end() - 1);
    for (std::uint32_t c = 0; c < pairs.size(); ++c)
      impulse_pairs[fill[column_of_pair[c]]++] = c;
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
    law.dispatch([&](auto law_) {
      using Law = decltype(law_);
      auto add_springs = [&](const ContactCoefficients &coefficients, double overlap,
                             const Vector &history) {
        energy.normal_spring +=
            Law::normal_energy_share * coefficients.normal_stiffness * overlap * overlap;
        energy.tangential_spring += 0.5 * coefficients.tangential_stiffness * history.squaredNorm();
      };
      for (std::size_t c = 0; c < pairs.size(); ++c)
        if (pair_flags[c] & touching_flag)
          {
            const std::uint32_t i = pairs[c].first, j = pairs[c].second;
            const double overlap = set.radius[i] + set.radius[j] -
                                   pair_offset(c, set.position[i], set.position[j]).norm();
            add_springs(
                pair_law<Law>(i, j, 1.0 / (set.inverse_mass[i] + set.inverse_mass[j]), overlap),
                overlap, pair_history[c]);
          }
      for (std::size_t i = 0; i < set.size(); ++i)
        for (int k = 0; k < wall_contact_count[i]; ++k)
          {
            const double overlap = wall_state[i * std::size_t(wall_slots) + k].overlap;
            add_springs(wall_law<Law>(i, overlap), overlap,
                        wall_slot[i * std::size_t(wall_slots) + k].history);
          }
    });
    return energy;
  }

  std::vector<Simulation::ContactRecord> Simulation::contacts() const
  {
    const bool implicit = integration == DashpotIntegration::implicit_update;
    if (!contacts_current || (implicit && !impulses_recorded))
      throw std::logic_error("Simulation::contacts(): no step since the state was restored, or "
                             "the last step did not record its dashpot impulses "
                             "(record_contact_forces)");
    std::vector<ContactRecord> result;
    for (std::size_t c = 0; c < pairs.size(); ++c)
      if (pair_flags[c] & touching_flag)
        {
          const std::uint32_t i = pairs[c].first;
          const std::uint32_t j = pairs[c].second;
          const Vector offset = pair_offset(c, set.position[i], set.position[j]);
          const Vector normal = offset.normalized();
          const Vector force =
              pair_load[c].force + (implicit ? Vector(pair_impulse[c] / dt) : Vector::Zero());
          result.push_back({i, static_cast<std::int32_t>(j),
                            set.position[i] - pair_load[c].lever_first * normal, force, offset});
        }
    for (std::size_t i = 0; i < set.size(); ++i)
      for (int k = 0; k < wall_contact_count[i]; ++k)
        {
          const std::size_t slot = i * std::size_t(wall_slots) + k;
          const ContactState &state = wall_state[slot];
          const Vector force =
              state.force + (implicit ? Vector(wall_impulse[slot] / dt) : Vector::Zero());
          result.push_back({static_cast<std::uint32_t>(i), -1,
                            set.position[i] - state.lever * state.normal, force,
                            state.lever * state.normal});
        }
    return result;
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
