#pragma once

#include <dem/parameters.h>

#include <string>
#include <vector>

namespace dem
{
  /// One limit on the time step of the explicit parts of the integrator.
  struct TimeStepLimit
  {
    std::string name;        ///< key in summary.json: dem.stability.<name>
    std::string description; ///< what it limits, for messages
    double value;            ///< [s]
    bool refuses;            ///< a dt above it is refused (unless allowed); else a warning
    bool applies =
        true; ///< false: reported only (the explicit dashpot limits with implicit dashpots)
    bool cluster = false; ///< a packed cluster's limit, which allow_beyond_cluster_limits accepts
  };

  /// The stability limits (docs/dem.md, "Stability limits") for the smallest
  /// particles of a case (they have the smallest mass, hence the smallest
  /// limits): the normal spring of one pair and of a particle on a wall,
  /// dt < 2 sqrt(m*/k_n); a packed cluster of the smallest class, whose largest
  /// eigenvalue is 4 k_n/m with 6 contacts (simple cubic) and 8 k_n/m with 12
  /// (FCC), dt < 2 / sqrt(lambda); the tangential spring of one pair with its
  /// rotation, effective mass 2/7 m*, dt < 2 sqrt(2/7 m*/k_t), and of the
  /// clusters, whose eigenvalue grows by z/3 as the normal one does; and, for
  /// explicit dashpots, dt < 2 m*/gamma_n and dt < 2 (2/7) m*/gamma_t.
  /// With Hertz-Mindlin the stiffnesses and dashpots are those at the
  /// largest overlap a run allows, @p largest_overlap_share of d_min
  /// (DEM/Maximum overlap): k_n the tangent stiffness 2 E* sqrt(R* delta).
  std::vector<TimeStepLimit> time_step_limits(const ContactParameters &contact,
                                              double smallest_diameter, double density,
                                              double largest_overlap_share = 0.1);

  /// Throws InputError if dt exceeds a refusing limit: the message names the
  /// limit, its value, dt and the remedies. Returns the warnings for the
  /// limits dt exceeds that only warn, or that are allowed: all with
  /// @p allow_unstable, the packed clusters' with @p allow_beyond_cluster_limits.
  std::vector<std::string> check_time_step(const std::vector<TimeStepLimit> &limits,
                                           double time_step, bool allow_unstable,
                                           bool allow_beyond_cluster_limits);

  /// Steps per contact time t_c = pi sqrt(m*/k_n) of the smallest pair and of
  /// the smallest particle on a wall (the undamped linear spring's); with
  /// Hertz-Mindlin the undamped contact time (hertz_contact_time) of an
  /// impact whose deepest overlap is 1 % of d_min, the seed's rigidity limit.
  struct ContactResolution
  {
    double pair;
    double wall;
  };
  ContactResolution steps_per_smallest_contact(const ContactParameters &contact,
                                               double smallest_diameter, double density,
                                               double time_step);
} // namespace dem
