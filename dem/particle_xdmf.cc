#include <base/atomic_file.h>
#include <base/hdf5_file.h>
#include <dem/particle_xdmf.h>

#include <algorithm>
#include <iomanip>
#include <ostream>
#include <tuple>

namespace dem
{
  namespace
  {
    namespace fs = std::filesystem;

    /// @p file of @p folder as the index needs it; throws if it is no snapshot.
    ParticleSnapshotEntry entry_of(const fs::path &folder, const fs::path &file)
    {
      const base::Hdf5Reader reader(folder / file);
      ParticleSnapshotEntry entry;
      entry.file = file;
      entry.rotations = reader.read_attribute<double>("/", "rotations");
      entry.time = reader.read_attribute<double>("/", "time_s");
      entry.step = reader.read_attribute<std::int64_t>("/", "step");
      entry.n_particles = reader.shape("particles/position").at(0);
      entry.has_index = reader.exists("particles/index");
      entry.has_velocity = reader.exists("particles/velocity");
      entry.has_angular_velocity = reader.exists("particles/angular_velocity");
      if (reader.exists("contacts/particle_pairs"))
        entry.n_pair_lines = reader.shape("contacts/particle_pairs").at(0);
      return entry;
    }

    /// A reference to dataset @p name of @p file, relative to the folder.
    std::string hdf(const ParticleSnapshotEntry &entry, const std::string &name)
    {
      return entry.file.generic_string() + ":/" + name;
    }

    void write_data_item(std::ostream &out, const std::string &indent,
                         const std::string &dimensions, const char *number_type,
                         const std::string &reference)
    {
      out << indent << "<DataItem Dimensions=\"" << dimensions << "\" NumberType=\"" << number_type
          << "\" Precision=\"8\" Format=\"HDF\">" << reference << "</DataItem>\n";
    }

    void write_attribute(std::ostream &out, const ParticleSnapshotEntry &entry,
                         const std::string &name, const std::string &dataset, std::size_t rows,
                         int components, const char *center, const char *number_type = "Float")
    {
      out << "     <Attribute Name=\"" << name << "\" AttributeType=\""
          << (components == 1 ? "Scalar" : "Vector") << "\" Center=\"" << center << "\">\n";
      write_data_item(out, "      ",
                      std::to_string(rows) +
                          (components > 1 ? " " + std::to_string(components) : ""),
                      number_type, hdf(entry, dataset));
      out << "     </Attribute>\n";
    }

    void write_geometry(std::ostream &out, const ParticleSnapshotEntry &entry)
    {
      out << "     <Geometry GeometryType=\"XYZ\">\n";
      write_data_item(out, "      ", std::to_string(entry.n_particles) + " 3", "Float",
                      hdf(entry, "particles/position"));
      out << "     </Geometry>\n";
    }
  } // namespace

  std::vector<ParticleSnapshotEntry> particle_snapshots(const fs::path &output_directory)
  {
    std::vector<ParticleSnapshotEntry> entries;
    const fs::path snapshots = output_directory / "snapshots";
    if (fs::is_directory(snapshots))
      for (const auto &item : fs::directory_iterator(snapshots))
        if (item.is_regular_file() && item.path().extension() == ".h5" &&
            item.path().filename().string().rfind("rotation_", 0) == 0)
          entries.push_back(
              entry_of(output_directory, fs::path("snapshots") / item.path().filename()));
    std::sort(entries.begin(), entries.end(), [](const auto &a, const auto &b) {
      return std::tie(a.step, a.rotations, a.file) < std::tie(b.step, b.rotations, b.file);
    });
    if (fs::exists(output_directory / "particles.h5"))
      {
        ParticleSnapshotEntry last = entry_of(output_directory, "particles.h5");
        if (entries.empty() || last.step > entries.back().step)
          entries.push_back(std::move(last));
      }
    return entries;
  }

  void write_particles_xdmf(const fs::path &output_directory)
  {
    const std::vector<ParticleSnapshotEntry> entries = particle_snapshots(output_directory);
    if (entries.empty())
      return;
    base::write_text_file_atomically(output_directory / "particles.xdmf", [&](std::ostream &out) {
      out << std::setprecision(17);
      out << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
          << "  <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
      for (const ParticleSnapshotEntry &entry : entries)
        {
          const std::size_t n = entry.n_particles;
          out << "   <Grid Name=\"" << entry.file.stem().string()
              << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
              << "    <Time Value=\"" << entry.rotations << "\"/>\n"
              << "    <Information Name=\"time_s\" Value=\"" << entry.time << "\"/>\n"
              << "    <Grid Name=\"particles\" GridType=\"Uniform\">\n"
              << "     <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
              << "\" NodesPerElement=\"1\"";
          // The XDMF 3 reader makes no vertices without the connectivity.
          if (entry.has_index)
            {
              out << ">\n";
              write_data_item(out, "      ", std::to_string(n), "Int",
                              hdf(entry, "particles/index"));
              out << "     </Topology>\n";
            }
          else
            out << "/>\n";
          write_geometry(out, entry);
          if (entry.has_index)
            write_attribute(out, entry, "index", "particles/index", n, 1, "Node", "Int");
          write_attribute(out, entry, "radius", "particles/radius", n, 1, "Node");
          write_attribute(out, entry, "size_class", "particles/size_class", n, 1, "Node", "Int");
          if (entry.has_velocity)
            write_attribute(out, entry, "velocity", "particles/velocity", n, 3, "Node");
          if (entry.has_angular_velocity)
            write_attribute(out, entry, "angular_velocity", "particles/angular_velocity", n, 3,
                            "Node");
          out << "    </Grid>\n";
          // Readers refuse empty datasets: a snapshot without touching pairs has no network.
          if (const std::size_t lines = entry.n_pair_lines; lines > 0)
            {
              out << "    <Grid Name=\"contacts\" GridType=\"Uniform\">\n"
                  << "     <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << lines
                  << "\" NodesPerElement=\"2\">\n";
              write_data_item(out, "      ", std::to_string(lines) + " 2", "Int",
                              hdf(entry, "contacts/particle_pairs"));
              out << "     </Topology>\n";
              write_geometry(out, entry);
              write_attribute(out, entry, "force", "contacts/particle_pair_force", lines, 3,
                              "Cell");
              out << "    </Grid>\n";
            }
          out << "   </Grid>\n";
        }
      out << "  </Grid>\n </Domain>\n</Xdmf>\n";
    });
  }
} // namespace dem
