#pragma once
// How a contact's tangential history, the spring's displacement xi, follows
// the contact as its bodies turn and roll: the force stage's transport, kept
// apart so that tests hold it to its exact counterparts.

#include <dem/particle_set.h>

#include <cmath>

namespace dem
{
  /// The history turned with the contact's frame over a step: by the
  /// rotation vector w = dt (omega_1 + omega_2) / 2, the mean spin of the two
  /// bodies (a wall's body turns with the drum). A pair turned rigidly turns
  /// its frame at its spin, about the normal (twist) as across it, and its
  /// spring keeps its force in that frame. Rodrigues' formula,
  /// R xi = xi + (sin t / t) w x xi + ((1 - cos t) / t^2) w x (w x xi) with
  /// t = |w|, its coefficients to fourth order in t: the omitted terms are
  /// t^6 / 5040 relative, below rounding for t < 1e-2 (a step turns a
  /// grain by 1e-4 rad in the drums here), without a square root or a sine.
  [[gnu::always_inline]] inline Vector turned_with_frame(const Vector &history,
                                                         const Vector &rotation)
  {
    const double t2 = rotation.squaredNorm();
    const Vector once = rotation.cross(history);
    return history + (1 - t2 / 6 * (1 - t2 / 20)) * once +
           (0.5 - t2 / 24 * (1 - t2 / 30)) * rotation.cross(once);
  }

  /// Keeps a tangential displacement in the current tangent plane where the
  /// normal turned otherwise than the bodies (as they roll on each other):
  /// drop its normal part and restore its length. After turned_with_frame,
  /// for a pair turned rigidly, it changes nothing.
  [[gnu::always_inline]] inline Vector rotate_into_tangent_plane(const Vector &history,
                                                                 const Vector &normal)
  {
    const double length_squared = history.squaredNorm();
    if (length_squared == 0)
      return history;
    Vector in_plane = history - history.dot(normal) * normal;
    const double in_plane_squared = in_plane.squaredNorm();
    return in_plane_squared > 0 ? Vector(in_plane * std::sqrt(length_squared / in_plane_squared))
                                : Vector::Zero();
  }
} // namespace dem
