#include <coupling/coarse_graining_io.h>

#include <base/atomic_file.h>
#include <base/enum_names.h>

#include <algorithm>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace coupling
{
  namespace
  {
    namespace fs = std::filesystem;

    constexpr base::EnumNames<Coordinates, 4> coordinate_names{
        {{Coordinates::volume, "volume"},
         {Coordinates::cross_section, "cross_section"},
         {Coordinates::along_y, "along_y"},
         {Coordinates::along_line, "along_line"}}};

    /// The order in which a grid's nodes are stored: for XDMF's co-rectilinear
    /// meshes the last lab axis (x) runs fastest, then y, then z; the fields
    /// hold the first grid axis slowest. 1-D grids are stored as they are.
    std::vector<std::size_t> storage_order(const Grid &grid)
    {
      std::vector<std::size_t> order(grid.n_nodes());
      if (grid.dimension() == 1)
        for (std::size_t a = 0; a < order.size(); ++a)
          order[a] = a;
      else if (grid.dimension() == 2) // (x, z) to z slowest
        for (std::size_t i = 0; i < grid.n[0]; ++i)
          for (std::size_t k = 0; k < grid.n[1]; ++k)
            order[k * grid.n[0] + i] = i * grid.n[1] + k;
      else // (x, y, z) to z slowest, x fastest
        for (std::size_t i = 0; i < grid.n[0]; ++i)
          for (std::size_t j = 0; j < grid.n[1]; ++j)
            for (std::size_t k = 0; k < grid.n[2]; ++k)
              order[(k * grid.n[1] + j) * grid.n[0] + i] = (i * grid.n[1] + j) * grid.n[2] + k;
      return order;
    }

    /// Dimensions of a stored field with @p components per node (1, 3, 9).
    std::vector<std::size_t> stored_shape(const Grid &grid, std::size_t components)
    {
      std::vector<std::size_t> shape;
      if (grid.dimension() == 1)
        shape = {grid.n[0]};
      else if (grid.dimension() == 2)
        shape = {grid.n[1], 1, grid.n[0]};
      else
        shape = {grid.n[2], grid.n[1], grid.n[0]};
      if (components > 1)
        shape.push_back(components);
      return shape;
    }

    struct StoredField
    {
      std::string name;
      std::size_t components;
      std::string unit;
    };

    /// The fields as written, with their components per node and units.
    std::vector<StoredField> stored_fields(int n_classes)
    {
      std::vector<StoredField> fields{{"volume_fraction", 1, "1"},
                                      {"density", 1, "kg/m^3"},
                                      {"velocity", 3, "m/s"},
                                      {"kinetic_stress", 9, "Pa"},
                                      {"contact_stress", 9, "Pa"},
                                      {"stress", 9, "Pa"},
                                      {"velocity_gradient", 9, "1/s"},
                                      {"strain_rate", 9, "1/s"},
                                      {"shear_rate", 1, "1/s"},
                                      {"pressure", 1, "Pa"},
                                      {"granular_temperature", 1, "m^2/s^2"}};
      for (int k = 0; k < n_classes; ++k)
        {
          fields.push_back({"volume_fraction_class_" + std::to_string(k), 1, "1"});
          fields.push_back({"concentration_class_" + std::to_string(k), 1, "1"});
          fields.push_back({"velocity_class_" + std::to_string(k), 3, "m/s"});
        }
      return fields;
    }

    /// The values of @p field at @p node.
    void values_at(const CoarseGrainedFields &fields, const StoredField &field, std::size_t node,
                   double *out)
    {
      const std::string &name = field.name;
      auto copy = [&](const std::vector<double> &from, std::size_t n) {
        std::copy_n(&from[n * node], n, out);
      };
      if (name == "volume_fraction")
        copy(fields.volume_fraction, 1);
      else if (name == "density")
        copy(fields.density, 1);
      else if (name == "velocity")
        copy(fields.velocity, 3);
      else if (name == "kinetic_stress")
        copy(fields.kinetic_stress, 9);
      else if (name == "contact_stress")
        copy(fields.contact_stress, 9);
      else if (name == "stress")
        for (int ab = 0; ab < 9; ++ab)
          out[ab] = fields.kinetic_stress[9 * node + ab] + fields.contact_stress[9 * node + ab];
      else if (name == "velocity_gradient")
        copy(fields.velocity_gradient, 9);
      else if (name == "strain_rate") // E = (L + L^T) / 2
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b)
            out[3 * a + b] = 0.5 * (fields.velocity_gradient[9 * node + 3 * a + b] +
                                    fields.velocity_gradient[9 * node + 3 * b + a]);
      else if (name == "shear_rate")
        copy(fields.shear_rate, 1);
      else if (name == "pressure")
        copy(fields.pressure, 1);
      else if (name == "granular_temperature")
        copy(fields.granular_temperature, 1);
      else if (name.rfind("velocity_class_", 0) == 0)
        for (int a = 0; a < 3; ++a)
          out[a] = fields.class_velocity(node, std::stoi(name.substr(15)), a);
      else
        {
          const int k = std::stoi(name.substr(name.rfind('_') + 1));
          out[0] = name.rfind("concentration", 0) == 0
                       ? fields.concentration(node, k)
                       : fields.class_volume_fraction[node * fields.n_classes + k];
        }
    }

  } // namespace

  void write_coarse_grained_fields(base::Hdf5Writer &file, const std::string &group,
                                   const CoarseGrainedFields &fields, double rotations, double time)
  {
    const std::vector<std::size_t> order = storage_order(fields.grid);
    for (const StoredField &field : stored_fields(fields.n_classes))
      {
        std::vector<double> values(order.size() * field.components);
        for (std::size_t stored = 0; stored < order.size(); ++stored)
          values_at(fields, field, order[stored], &values[stored * field.components]);
        const std::string name = group + "/" + field.name;
        file.write(name, values, stored_shape(fields.grid, field.components));
        file.write_attribute(name, "unit", field.unit);
      }
    file.write_attribute(group, "rotations", rotations);
    file.write_attribute(group, "time_s", time);
  }

  void write_xdmf(const fs::path &path, const fs::path &h5, const Grid &grid, int n_classes,
                  const std::vector<std::pair<std::string, double>> &groups)
  {
    const auto dims = stored_shape(grid, 1);
    std::ostringstream dimensions;
    for (std::size_t a = 0; a < dims.size(); ++a)
      dimensions << (a ? " " : "") << dims[a];
    // Origin and spacing in XDMF's order, z y x; the cross-section lies at y = 0.
    const double x0 = grid.origin[0];
    const double y0 = grid.dimension() == 3 ? grid.origin[1] : 0;
    const double z0 = grid.origin[grid.dimension() - 1];
    base::write_text_file_atomically(path, [&](std::ostream &out) {
      out << std::setprecision(17);
      out << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
          << "  <Grid Name=\"fields\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
      for (const auto &[group, rotations] : groups)
        {
          out << "   <Grid Name=\"" << group << "\" GridType=\"Uniform\">\n"
              << "    <Time Value=\"" << rotations << "\"/>\n"
              << "    <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" << dimensions.str()
              << "\"/>\n"
              << "    <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
              << "     <DataItem Dimensions=\"3\" Format=\"XML\">" << z0 << " " << y0 << " " << x0
              << "</DataItem>\n"
              << "     <DataItem Dimensions=\"3\" Format=\"XML\">" << grid.spacing << " "
              << grid.spacing << " " << grid.spacing << "</DataItem>\n"
              << "    </Geometry>\n";
          for (const StoredField &field : stored_fields(n_classes))
            {
              const char *type = field.components == 1   ? "Scalar"
                                 : field.components == 3 ? "Vector"
                                                         : "Tensor";
              out << "    <Attribute Name=\"" << field.name << "\" AttributeType=\"" << type
                  << "\" Center=\"Node\">\n"
                  << "     <DataItem Dimensions=\"" << dimensions.str()
                  << (field.components > 1 ? " " + std::to_string(field.components) : "")
                  << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">"
                  << h5.filename().string() << ":/" << group << "/" << field.name << "</DataItem>\n"
                  << "    </Attribute>\n";
            }
          out << "   </Grid>\n";
        }
      out << "  </Grid>\n </Domain>\n</Xdmf>\n";
    });
  }

  namespace
  {
    Coordinates coordinates_named(const std::string &name)
    {
      for (const auto &[value, text] : coordinate_names)
        if (text == name)
          return value;
      throw std::runtime_error("unknown grid coordinates '" + name + "'");
    }
  } // namespace

  void write_grid(base::Hdf5Writer &file, const CoarseGrainedFields &fields)
  {
    file.write("grid/origin_m", fields.grid.origin);
    file.write("grid/nodes", std::vector<std::int64_t>(fields.grid.n.begin(), fields.grid.n.end()));
    file.write_attribute("/", "grid_coordinates",
                         std::string(base::to_string(coordinate_names, fields.grid.coordinates)));
    file.write_attribute("/", "spacing_m", fields.grid.spacing);
    file.write_attribute("/", "n_classes", static_cast<std::int64_t>(fields.n_classes));
  }

  CoarseGrainedFields read_coarse_grained_fields(const std::filesystem::path &path,
                                                 const std::string &group)
  {
    const base::Hdf5Reader file(path);
    CoarseGrainedFields fields;
    fields.grid.coordinates =
        coordinates_named(file.read_attribute<std::string>("/", "grid_coordinates"));
    fields.grid.spacing = file.read_attribute<double>("/", "spacing_m");
    fields.grid.origin = file.read<double>("grid/origin_m").values;
    for (const std::int64_t n : file.read<std::int64_t>("grid/nodes").values)
      fields.grid.n.push_back(static_cast<std::size_t>(n));
    fields.n_classes = static_cast<int>(file.read_attribute<std::int64_t>("/", "n_classes"));
    const std::size_t n = fields.grid.n_nodes();
    const std::vector<std::size_t> order = storage_order(fields.grid);
    auto read = [&](const std::string &name, std::size_t components) {
      const auto data = file.read<double>(group + "/" + name);
      if (data.values.size() != n * components)
        throw std::runtime_error(path.string() + ": " + group + "/" + name +
                                 " does not match the grid");
      std::vector<double> values(n * components);
      for (std::size_t stored = 0; stored < n; ++stored)
        std::copy_n(&data.values[stored * components], components,
                    &values[order[stored] * components]);
      return values;
    };
    fields.volume_fraction = read("volume_fraction", 1);
    fields.density = read("density", 1);
    fields.velocity = read("velocity", 3);
    fields.kinetic_stress = read("kinetic_stress", 9);
    fields.contact_stress = read("contact_stress", 9);
    fields.velocity_gradient = read("velocity_gradient", 9);
    fields.shear_rate = read("shear_rate", 1);
    fields.pressure = read("pressure", 1);
    fields.granular_temperature = read("granular_temperature", 1);
    fields.class_volume_fraction.resize(n * fields.n_classes);
    for (int k = 0; k < fields.n_classes; ++k)
      {
        const auto values = read("volume_fraction_class_" + std::to_string(k), 1);
        for (std::size_t node = 0; node < n; ++node)
          fields.class_volume_fraction[node * fields.n_classes + k] = values[node];
      }
    // Files from before the class velocities were written have none: the
    // kinematic fit then says so.
    if (file.exists(group + "/velocity_class_0"))
      {
        fields.class_volume_flux.resize(3 * n * fields.n_classes);
        for (int k = 0; k < fields.n_classes; ++k)
          {
            const auto values = read("velocity_class_" + std::to_string(k), 3);
            for (std::size_t node = 0; node < n; ++node)
              for (int a = 0; a < 3; ++a)
                fields.class_volume_flux[3 * (node * fields.n_classes + k) + a] =
                    fields.class_volume_fraction[node * fields.n_classes + k] *
                    values[3 * node + a];
          }
      }
    fields.momentum.resize(3 * n);
    for (std::size_t a = 0; a < 3 * n; ++a)
      fields.momentum[a] = fields.density[a / 3] * fields.velocity[a];
    return fields;
  }
  std::vector<CoarseGrainedFields> read_snapshot_fields(const std::filesystem::path &file,
                                                        std::vector<double> *rotations)
  {
    std::vector<std::string> groups;
    {
      const base::Hdf5Reader reader(file);
      while (reader.exists("snapshot_" + std::to_string(groups.size())))
        {
          groups.push_back("snapshot_" + std::to_string(groups.size()));
          if (rotations)
            rotations->push_back(reader.read_attribute<double>(groups.back(), "rotations"));
        }
    }
    std::vector<CoarseGrainedFields> snapshots;
    for (const std::string &group : groups)
      snapshots.push_back(read_coarse_grained_fields(file, group));
    return snapshots;
  }
} // namespace coupling
