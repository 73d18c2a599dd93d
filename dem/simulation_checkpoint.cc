// Checkpoints of a Simulation: its whole state in HDF5 datasets, so that a
// restored run continues bit for bit.

#include <dem/simulation.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace dem
{
  namespace
  {
    std::vector<double> flatten(const std::vector<Vector> &vectors)
    {
      std::vector<double> values(3 * vectors.size());
      for (std::size_t i = 0; i < vectors.size(); ++i)
        for (int d = 0; d < 3; ++d)
          values[3 * i + d] = vectors[i][d];
      return values;
    }

    std::vector<Vector> unflatten(const base::Hdf5Dataset<double> &data, const std::string &name)
    {
      if (data.values.size() % 3 != 0)
        throw std::runtime_error("checkpoint dataset " + name + " is not a list of 3-vectors");
      std::vector<Vector> vectors(data.values.size() / 3);
      for (std::size_t i = 0; i < vectors.size(); ++i)
        vectors[i] = Vector(data.values[3 * i], data.values[3 * i + 1], data.values[3 * i + 2]);
      return vectors;
    }

    template <typename T>
    std::vector<std::int64_t> as_integers(const std::vector<T> &values)
    {
      return std::vector<std::int64_t>(values.begin(), values.end());
    }

    /// Reads @p name and checks it holds @p expected values (when given).
    template <typename T>
    std::vector<T> read_values(const base::Hdf5Reader &file, const std::string &name,
                               std::size_t expected = std::size_t(-1))
    {
      auto data = file.read<T>(name);
      if (expected != std::size_t(-1) && data.values.size() != expected)
        throw std::runtime_error("checkpoint dataset " + name + " holds " +
                                 std::to_string(data.values.size()) + " values, expected " +
                                 std::to_string(expected));
      return std::move(data.values);
    }
  } // namespace

  void Simulation::write_checkpoint(base::Hdf5Writer &file, const std::string &group) const
  {
    const std::string g = group + "/";
    const std::size_t n = set.size();
    file.write(g + "particles/position", flatten(set.position), {n, 3});
    file.write(g + "particles/velocity", flatten(set.velocity), {n, 3});
    file.write(g + "particles/angular_velocity", flatten(set.angular_velocity), {n, 3});
    file.write(g + "particles/force", flatten(set.force), {n, 3});
    file.write(g + "particles/torque", flatten(set.torque), {n, 3});
    file.write(g + "particles/radius", set.radius);
    file.write(g + "particles/mass", set.mass);
    file.write(g + "particles/inverse_mass", set.inverse_mass);
    file.write(g + "particles/inverse_inertia", set.inverse_inertia);
    file.write(g + "particles/size_class", as_integers(set.size_class));
    file.write(g + "particles/lost", as_integers(lost));

    file.write(g + "clock/time", std::vector<double>{current_time});
    file.write(g + "clock/step", std::vector<std::int64_t>{n_steps});
    file.write(g + "clock/neighbor_rebuilds", std::vector<std::int64_t>{n_rebuilds});
    file.write(g + "drum/angle", std::vector<double>{boundary.angle()});
    file.write(g + "drum/angular_velocity", std::vector<double>{boundary.angular_velocity});

    std::vector<std::int64_t> first, second, flags;
    for (std::size_t c = 0; c < pairs.size(); ++c)
      {
        first.push_back(pairs[c].first);
        second.push_back(pairs[c].second);
        flags.push_back(pair_flags[c] & (touching_flag | sliding_flag));
      }
    file.write(g + "pairs/first", first);
    file.write(g + "pairs/second", second);
    file.write(g + "pairs/state", flags);
    file.write(g + "pairs/history", flatten(pair_history), {pairs.size(), 3});
    file.write(g + "pairs/image", as_integers(pair_image));
    file.write(g + "pairs/axial_period", std::vector<double>{axial_period});

    std::vector<std::int64_t> slot_wall, slot_sliding;
    std::vector<Vector> slot_normal, slot_history;
    for (const WallSlot &slot : wall_slot)
      {
        slot_wall.push_back(slot.wall);
        slot_normal.push_back(slot.normal);
        slot_history.push_back(slot.history);
        slot_sliding.push_back(slot.sliding);
      }
    file.write(g + "wall_slots/wall", slot_wall);
    file.write(g + "wall_slots/sliding", slot_sliding);
    file.write(g + "wall_slots/normal", flatten(slot_normal), {slot_normal.size(), 3});
    file.write(g + "wall_slots/history", flatten(slot_history), {slot_history.size(), 3});

    file.write(g + "rebuild/position", flatten(position_at_rebuild), {n, 3});
    file.write(g + "rebuild/drum_position", flatten(drum_position_at_rebuild),
               {drum_position_at_rebuild.size(), 3});
    file.write(g + "rebuild/mesh_candidate_start", as_integers(mesh_candidate_start));
    file.write(g + "rebuild/mesh_candidates", as_integers(mesh_candidates));
  }

  void Simulation::read_checkpoint(const base::Hdf5Reader &file, const std::string &group)
  {
    contacts_current = false;
    impulses_recorded = false;
    const std::string g = group + "/";
    const std::size_t n = set.size();
    auto vectors = [&](const std::string &name, std::size_t expected) {
      auto result = unflatten(file.read<double>(g + name), g + name);
      if (result.size() != expected)
        throw std::runtime_error("checkpoint dataset " + g + name + " holds " +
                                 std::to_string(result.size()) + " vectors, expected " +
                                 std::to_string(expected));
      return result;
    };
    set.position = vectors("particles/position", n);
    set.velocity = vectors("particles/velocity", n);
    set.angular_velocity = vectors("particles/angular_velocity", n);
    set.force = vectors("particles/force", n);
    set.torque = vectors("particles/torque", n);
    set.radius = read_values<double>(file, g + "particles/radius", n);
    set.mass = read_values<double>(file, g + "particles/mass", n);
    set.inverse_mass = read_values<double>(file, g + "particles/inverse_mass", n);
    set.inverse_inertia = read_values<double>(file, g + "particles/inverse_inertia", n);
    const auto classes = read_values<std::int64_t>(file, g + "particles/size_class", n);
    set.size_class.assign(classes.begin(), classes.end());
    const auto lost_flags = read_values<std::int64_t>(file, g + "particles/lost", n);
    lost.assign(lost_flags.begin(), lost_flags.end());
    n_lost = 0;
    first_lost = -1;
    for (std::size_t i = 0; i < n; ++i)
      if (lost[i] && n_lost++ == 0)
        first_lost = static_cast<std::int64_t>(i);

    current_time = read_values<double>(file, g + "clock/time", 1)[0];
    n_steps = read_values<std::int64_t>(file, g + "clock/step", 1)[0];
    n_rebuilds = read_values<std::int64_t>(file, g + "clock/neighbor_rebuilds", 1)[0];
    boundary.set_angle(read_values<double>(file, g + "drum/angle", 1)[0]);
    boundary.angular_velocity = read_values<double>(file, g + "drum/angular_velocity", 1)[0];

    const auto first = read_values<std::int64_t>(file, g + "pairs/first");
    const auto second = read_values<std::int64_t>(file, g + "pairs/second", first.size());
    const auto flags = read_values<std::int64_t>(file, g + "pairs/state", first.size());
    pair_history = vectors("pairs/history", first.size());
    pairs.resize(first.size());
    pair_flags.assign(first.size(), 0);
    for (std::size_t c = 0; c < first.size(); ++c)
      {
        if (first[c] < 0 || second[c] <= first[c] || std::size_t(second[c]) >= n)
          throw std::runtime_error("checkpoint pair " + std::to_string(c) + " is not a pair of " +
                                   std::to_string(n) + " particles");
        pairs[c] = {static_cast<std::uint32_t>(first[c]), static_cast<std::uint32_t>(second[c])};
        pair_flags[c] = static_cast<unsigned char>(flags[c] & (touching_flag | sliding_flag));
      }
    // Checkpoints from before the periodic axis have no images: all 0.
    pair_image.assign(first.size(), 0);
    if (file.exists(g + "pairs/image"))
      {
        const double period = read_values<double>(file, g + "pairs/axial_period", 1)[0];
        if (period != axial_period)
          throw std::runtime_error("checkpoint of an axial period of " + std::to_string(period) +
                                   " m, this simulation's is " + std::to_string(axial_period) +
                                   " m");
        const auto images = read_values<std::int64_t>(file, g + "pairs/image", first.size());
        for (std::size_t c = 0; c < first.size(); ++c)
          {
            if (std::abs(images[c]) > (axial_period > 0 ? 1 : 0))
              throw std::runtime_error("checkpoint pair " + std::to_string(c) +
                                       " has the periodic image " + std::to_string(images[c]));
            pair_image[c] = static_cast<signed char>(images[c]);
          }
      }
    index_pairs_by_particle();

    const auto slot_walls =
        read_values<std::int64_t>(file, g + "wall_slots/wall", wall_slot.size());
    const auto slot_normals = vectors("wall_slots/normal", wall_slot.size());
    const auto slot_histories = vectors("wall_slots/history", wall_slot.size());
    const auto slot_sliding =
        read_values<std::int64_t>(file, g + "wall_slots/sliding", wall_slot.size());
    for (std::size_t s = 0; s < wall_slot.size(); ++s)
      wall_slot[s] = {static_cast<int>(slot_walls[s]), slot_normals[s], slot_histories[s],
                      slot_sliding[s] != 0};
    // Slots are packed from each particle's first: its count of wall contacts.
    for (std::size_t i = 0; i < n; ++i)
      {
        int count = 0;
        while (count < wall_slots && wall_slot[i * wall_slots + count].wall >= 0)
          ++count;
        wall_contact_count[i] = static_cast<unsigned char>(count);
      }
    // Each particle's contacts at the last evaluation, pairs and walls, as
    // the implicit stage divides its creep among them.
    contact_count.assign(n, 0);
    std::vector<unsigned> touching(wall_contact_count.begin(), wall_contact_count.end());
    for (std::size_t c = 0; c < pairs.size(); ++c)
      if (pair_flags[c] & touching_flag)
        {
          ++touching[pairs[c].first];
          ++touching[pairs[c].second];
        }
    for (std::size_t i = 0; i < n; ++i)
      contact_count[i] = static_cast<unsigned char>(std::min(touching[i], 255u));

    // The peak overlap counts from the restored state, as it does in the
    // run that wrote the checkpoint right after taking it.
    peak = PeakOverlap{};
    position_at_rebuild = vectors("rebuild/position", n);
    drum_position_at_rebuild = vectors("rebuild/drum_position", boundary.mesh ? n : 0);
    order_impulses();
    for (std::size_t i = 0; i < n; ++i)
      refresh_sphere(i);
    const auto starts = read_values<std::int64_t>(file, g + "rebuild/mesh_candidate_start");
    mesh_candidate_start.assign(starts.begin(), starts.end());
    const auto candidates = read_values<std::int64_t>(file, g + "rebuild/mesh_candidates");
    mesh_candidates.assign(candidates.begin(), candidates.end());
    if (boundary.mesh && mesh_candidate_start.size() != n + 1)
      throw std::runtime_error("checkpoint mesh candidate lists do not fit " + std::to_string(n) +
                               " particles");
  }
} // namespace dem
