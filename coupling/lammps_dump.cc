#include <coupling/lammps_dump.h>

#include <base/atomic_file.h>
#include <base/hdf5_file.h>
#include <base/input_error.h>
#include <base/progress_reporter.h>
#include <coupling/dem_stage.h>
#include <dem/drum_run.h>
#include <dem/lammps_data.h>
#include <dem/neighbor_search.h>
#include <dem/particle_xdmf.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include <fnmatch.h>

namespace coupling
{
  namespace
  {
    namespace fs = std::filesystem;
    using Eigen::Vector3d;

    std::vector<std::string> words_of(const std::string &text)
    {
      std::istringstream in(text);
      return {std::istream_iterator<std::string>(in), std::istream_iterator<std::string>()};
    }

    template <typename T>
    bool parse(const std::string &word, T &value)
    {
      return dem::parse_number(word, value);
    }

    /// The three numbers of a text such as "0 0 0" or "1e-3, 0, 2e-3".
    bool parse_vector(std::string text, Vector3d &value)
    {
      std::replace(text.begin(), text.end(), ',', ' ');
      const std::vector<std::string> words = words_of(text);
      if (words.size() != 3)
        return false;
      for (int a = 0; a < 3; ++a)
        if (!parse(words[a], value[a]))
          return false;
      return true;
    }

    /// The lines of a dump file with their numbers, for messages.
    class DumpLines
    {
    public:
      explicit DumpLines(const fs::path &file)
          : file(file)
          , in(file)
      {
        if (!in)
          throw base::InputError("cannot read LAMMPS dump file " + file.string());
      }

      /// The next line; false at the end of the file.
      bool next(std::string &line)
      {
        if (!std::getline(in, line))
          {
            content = "the end of the file";
            return false;
          }
        ++number;
        if (!line.empty() && line.back() == '\r')
          line.pop_back();
        content = line;
        return true;
      }

      /// The next line, split into words; fails with @p expected at the end.
      std::vector<std::string> next_words(const std::string &expected)
      {
        std::string line;
        if (!next(line))
          fail(expected);
        return words_of(line);
      }

      [[noreturn]] void fail(const std::string &expected) const
      {
        throw base::InputError(file.string() + ":" + std::to_string(number) + ": expected " +
                               expected + ", found '" + content + "'");
      }

      const fs::path &path() const { return file; }
      std::size_t line_number() const { return number; }

    private:
      fs::path file;
      std::ifstream in;
      std::size_t number = 0;
      std::string content;
    };

    /// The position of each named column of an ATOMS header, -1 where absent.
    struct AtomColumns
    {
      int id = -1, type = -1, radius = -1, diameter = -1;
      int position[3] = {-1, -1, -1}, velocity[3] = {-1, -1, -1}, omega[3] = {-1, -1, -1};
    };

    AtomColumns atom_columns(const std::vector<std::string> &names, const DumpLines &lines)
    {
      AtomColumns columns;
      for (int c = 0; c < static_cast<int>(names.size()); ++c)
        {
          const std::string &name = names[c];
          for (int a = 0; a < 3; ++a)
            {
              const std::string axis(1, char('x' + a));
              if (name == axis || name == axis + "u")
                columns.position[a] = c;
              else if (name == "v" + axis)
                columns.velocity[a] = c;
              else if (name == "omega" + axis)
                columns.omega[a] = c;
              else if (name == axis + "s" || name == axis + "su")
                lines.fail("unscaled positions (x y z or xu yu zu), not the scaled '" + name + "'");
            }
          if (name == "id")
            columns.id = c;
          else if (name == "type")
            columns.type = c;
          else if (name == "radius")
            columns.radius = c;
          else if (name == "diameter")
            columns.diameter = c;
        }
      auto has = [](const int(&c)[3]) { return c[0] >= 0 && c[1] >= 0 && c[2] >= 0; };
      if (columns.id < 0 || !has(columns.position) || !has(columns.velocity) ||
          (columns.radius < 0 && columns.diameter < 0))
        lines.fail("'ITEM: ATOMS' with the columns id, x y z (or xu yu zu), vx vy vz and radius "
                   "or diameter, in any order");
      return columns;
    }

    /// A block's kind (ATOMS of dump custom, ENTRIES of dump local) and
    /// the names of its columns.
    struct BlockHeader
    {
      std::string kind;
      std::vector<std::string> columns;
    };

    /// The lines after ITEM: TIMESTEP up to the column header: the step, the
    /// count, the box, the columns.
    BlockHeader read_block_header(DumpLines &lines, std::int64_t &step, std::int64_t &count)
    {
      std::vector<std::string> words = lines.next_words("the timestep");
      if (words.size() != 1 || !parse(words[0], step))
        lines.fail("the timestep, one integer");
      words = lines.next_words("'ITEM: NUMBER OF ATOMS' or 'ITEM: NUMBER OF ENTRIES'");
      if (words.size() != 4 || words[0] != "ITEM:" || words[1] != "NUMBER" || words[2] != "OF" ||
          (words[3] != "ATOMS" && words[3] != "ENTRIES"))
        lines.fail("'ITEM: NUMBER OF ATOMS' or 'ITEM: NUMBER OF ENTRIES'");
      const std::string what = words[3];
      words = lines.next_words("the number of " + what);
      if (words.size() != 1 || !parse(words[0], count) || count < 0)
        lines.fail("the number of " + what + ", an integer >= 0");
      words = lines.next_words("'ITEM: BOX BOUNDS ...'");
      if (words.size() < 3 || words[0] != "ITEM:" || words[1] != "BOX" || words[2] != "BOUNDS")
        lines.fail("'ITEM: BOX BOUNDS ...'");
      for (int a = 0; a < 3; ++a)
        {
          words = lines.next_words("a line of the box bounds");
          double value;
          if (words.size() < 2 || words.size() > 3 ||
              !std::all_of(words.begin(), words.end(),
                           [&](const std::string &word) { return parse(word, value); }))
            lines.fail("a line of the box bounds: 'low high' (or 'low high tilt')");
        }
      words = lines.next_words("'ITEM: " + what + " ...'");
      if (words.size() < 2 || words[0] != "ITEM:" || words[1] != what)
        lines.fail("'ITEM: " + what + "' and the names of the columns");
      words.erase(words.begin(), words.begin() + 2);
      return {what, words};
    }

    /// The @p count rows of a block, each of @p n_columns numbers.
    template <typename Row>
    void read_rows(DumpLines &lines, std::int64_t count, std::size_t n_columns,
                   const std::string &what, Row &&row)
    {
      std::vector<double> values(n_columns);
      for (std::int64_t k = 0; k < count; ++k)
        {
          const std::string expected = what + " " + std::to_string(k + 1) + " of " +
                                       std::to_string(count) + ": " + std::to_string(n_columns) +
                                       " numbers";
          const std::vector<std::string> words = lines.next_words(expected);
          if (words.size() != n_columns)
            lines.fail(expected);
          for (std::size_t c = 0; c < n_columns; ++c)
            if (!parse(words[c], values[c]))
              lines.fail(expected + " (column " + std::to_string(c + 1) + " is not a number)");
          row(values);
        }
    }

    /// An integer held in a double column (ids, types), or a failure.
    std::int64_t integer_of(double value, const DumpLines &lines, const std::string &column)
    {
      if (value != std::floor(value) || std::abs(value) > 9e15)
        lines.fail("an integer in the column " + column);
      return static_cast<std::int64_t>(value);
    }

    void read_atoms(DumpLines &lines, std::int64_t step, std::int64_t count,
                    const std::vector<std::string> &names, std::size_t header_line,
                    LammpsDumps &dumps)
    {
      const AtomColumns c = atom_columns(names, lines);
      DumpedParticles block;
      block.file = lines.path();
      block.line = header_line;
      block.step = step;
      block.has_angular_velocity = c.omega[0] >= 0 && c.omega[1] >= 0 && c.omega[2] >= 0;
      struct Row
      {
        std::int64_t id, type;
        Vector3d x, v, w;
        double radius;
      };
      std::vector<Row> rows;
      read_rows(lines, count, names.size(), "atom", [&](const std::vector<double> &value) {
        Row row;
        row.id = integer_of(value[c.id], lines, "id");
        row.type = c.type >= 0 ? integer_of(value[c.type], lines, "type") : 0;
        row.radius = c.radius >= 0 ? value[c.radius] : 0.5 * value[c.diameter];
        if (!(row.radius > 0))
          lines.fail("a radius (or diameter) > 0");
        for (int a = 0; a < 3; ++a)
          {
            row.x[a] = value[c.position[a]];
            row.v[a] = value[c.velocity[a]];
            row.w[a] = block.has_angular_velocity ? value[c.omega[a]] : 0.0;
          }
        rows.push_back(row);
      });
      std::sort(rows.begin(), rows.end(), [](const Row &a, const Row &b) { return a.id < b.id; });
      for (std::size_t i = 0; i + 1 < rows.size(); ++i)
        if (rows[i].id == rows[i + 1].id)
          throw base::InputError(lines.path().string() + ":" + std::to_string(header_line) +
                                 ": timestep " + std::to_string(step) + " holds atom id " +
                                 std::to_string(rows[i].id) + " twice");
      for (const Row &row : rows)
        {
          block.id.push_back(row.id);
          block.type.push_back(row.type);
          block.position.push_back(row.x);
          block.velocity.push_back(row.v);
          block.angular_velocity.push_back(row.w);
          block.radius.push_back(row.radius);
        }
      dumps.particles.push_back(std::move(block));
    }

    void read_entries(DumpLines &lines, std::int64_t step, std::int64_t count,
                      const std::vector<std::string> &names,
                      const std::vector<std::string> &meaning, std::size_t header_line,
                      LammpsDumps &dumps)
    {
      std::string listed;
      for (const std::string &name : meaning)
        listed += (listed.empty() ? "" : " ") + name;
      if (names.size() != meaning.size())
        lines.fail(std::to_string(meaning.size()) + " columns as LAMMPS dump/Contact columns ('" +
                   listed + "') says");
      auto column = [&](const std::string &name) {
        const auto found = std::find(meaning.begin(), meaning.end(), name);
        return found == meaning.end() ? -1 : static_cast<int>(found - meaning.begin());
      };
      const int first = column("id1"), second = column("id2");
      const int force[3] = {column("fx"), column("fy"), column("fz")};
      const int point[3] = {column("cx"), column("cy"), column("cz")};
      if (first < 0 || second < 0 || force[0] < 0 || force[1] < 0 || force[2] < 0)
        throw base::InputError("LAMMPS dump/Contact columns = '" + listed +
                               "' must name id1, id2, fx, fy and fz (and may name cx cy cz)");
      const bool has_point = point[0] >= 0 && point[1] >= 0 && point[2] >= 0;
      DumpedContacts block;
      block.file = lines.path();
      block.line = header_line;
      block.step = step;
      read_rows(lines, count, names.size(), "contact", [&](const std::vector<double> &value) {
        block.first_id.push_back(integer_of(value[first], lines, "id1"));
        block.second_id.push_back(integer_of(value[second], lines, "id2"));
        block.force.emplace_back(value[force[0]], value[force[1]], value[force[2]]);
        if (has_point)
          block.point.emplace_back(value[point[0]], value[point[1]], value[point[2]]);
      });
      dumps.contacts.push_back(std::move(block));
    }

    /// x' = M (x - centre): the dump's frame turned so that the drum's axis
    /// lies along y, gravity along -z (a proper rotation).
    struct FrameChange
    {
      Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
      Vector3d centre = Vector3d::Zero();

      Vector3d point(const Vector3d &x) const { return rotation * (x - centre); }
      Vector3d vector(const Vector3d &v) const { return rotation * v; }
    };

    FrameChange frame_change(const LammpsDumpParameters &parameters)
    {
      FrameChange change;
      parse_vector(parameters.drum_centre, change.centre);
      switch (parameters.axis)
        {
        case DumpAxis::x: // (x, y, z) -> (-y, x, z)
          change.rotation << 0, -1, 0, 1, 0, 0, 0, 0, 1;
          break;
        case DumpAxis::z: // gravity along -y: (x, y, z) -> (x, -z, y)
          change.rotation << 1, 0, 0, 0, 0, -1, 0, 1, 0;
          break;
        case DumpAxis::y:
          break;
        }
      return change;
    }

    /// The distinct diameters of @p radius, ascending: values within a
    /// relative 1e-3 of each other (a dump's 6 digits) are one class.
    std::vector<double> distinct_diameters(std::vector<double> radius)
    {
      std::sort(radius.begin(), radius.end());
      // Each class's mean as its smallest diameter plus the mean excess, so
      // that a class of one diameter gets that diameter to the last bit.
      std::vector<double> smallest, excess;
      std::vector<std::size_t> members;
      for (const double r : radius)
        {
          if (smallest.empty() || 2 * r > smallest.back() * (1 + 1e-3))
            {
              smallest.push_back(2 * r);
              excess.push_back(0);
              members.push_back(0);
            }
          excess.back() += 2 * r - smallest.back();
          ++members.back();
        }
      std::vector<double> diameters;
      for (std::size_t k = 0; k < smallest.size(); ++k)
        diameters.push_back(smallest[k] + excess[k] / members[k]);
      return diameters;
    }

    /// file:line (timestep N) of a block of particles or contacts.
    template <typename Block>
    std::string where(const Block &block)
    {
      return block.file.string() + ":" + std::to_string(block.line) + " (timestep " +
             std::to_string(block.step) + ")";
    }

    /// A snapshot in this project's frame and layout, ready to be written.
    struct ImportedSnapshot
    {
      const DumpedParticles *dump = nullptr;
      double rotations = 0;
      std::vector<std::int64_t> size_class;
      std::vector<Vector3d> position, velocity, angular_velocity;
      std::vector<std::int64_t> first, second;
      std::vector<Vector3d> point, force;
      bool has_contacts = false;
    };

    std::vector<double> flat(const std::vector<Vector3d> &values)
    {
      std::vector<double> result;
      result.reserve(3 * values.size());
      for (const Vector3d &v : values)
        result.insert(result.end(), v.data(), v.data() + 3);
      return result;
    }

    /// The layout of dem::DrumRun's snapshots (docs/output_format.md), with
    /// particles/id and particles/index added.
    void write_snapshot(const fs::path &path, const ImportedSnapshot &snapshot, double time,
                        double drum_angle)
    {
      const std::size_t n = snapshot.position.size();
      fs::create_directories(path.parent_path());
      base::Hdf5Writer file(path);
      file.write("particles/id", snapshot.dump->id);
      std::vector<std::int64_t> index(n);
      std::iota(index.begin(), index.end(), 0);
      file.write("particles/index", index);
      file.write("particles/position", flat(snapshot.position), {n, 3});
      file.write("particles/velocity", flat(snapshot.velocity), {n, 3});
      file.write("particles/angular_velocity", flat(snapshot.angular_velocity), {n, 3});
      file.write("particles/radius", snapshot.dump->radius);
      file.write("particles/size_class", snapshot.size_class);
      file.write("contacts/first", snapshot.first);
      file.write("contacts/second", snapshot.second);
      file.write("contacts/point", flat(snapshot.point), {snapshot.point.size(), 3});
      file.write("contacts/force", flat(snapshot.force), {snapshot.force.size(), 3});
      file.write_attribute("/", "time_s", time);
      file.write_attribute("/", "step", snapshot.dump->step);
      file.write_attribute("/", "rotations", snapshot.rotations);
      file.write_attribute("/", "drum_angle_rad", drum_angle);
      file.write_attribute("/", "source", where(*snapshot.dump));
      file.commit();
    }

    /// A number of the case's parameters (JSON), or @p otherwise if absent.
    template <typename T>
    T case_value(const nlohmann::json &parameters, const std::string &section,
                 const std::string &name, T otherwise)
    {
      if (parameters.contains(section) && parameters[section].contains(name))
        return parameters[section][name].get<T>();
      return otherwise;
    }
  } // namespace

  void LammpsDumpParameters::validate() const
  {
    base::require_in_range("LAMMPS dump/Time step", time_step, time_step_range);
    base::require_in_range("LAMMPS dump/Rotation start step",
                           static_cast<double>(rotation_start_step), rotation_start_step_range);
    base::require_in_range("LAMMPS dump/Drum diameter", drum_diameter, drum_size_range);
    base::require_in_range("LAMMPS dump/Drum length", drum_length, drum_size_range);
    base::require_in_range("LAMMPS dump/Angular velocity", angular_velocity,
                           angular_velocity_range);
    if (words_of(file_pattern).size() != 1)
      throw base::InputError("LAMMPS dump/File pattern = '" + file_pattern +
                             "' must be one file name pattern (with * and ?), without blanks");
    Vector3d centre;
    if (!parse_vector(drum_centre, centre))
      throw base::InputError("LAMMPS dump/Drum centre = '" + drum_centre +
                             "' must be three numbers x y z [m]");
  }

  void read_lammps_dump(const fs::path &file, const std::vector<std::string> &contact_columns,
                        LammpsDumps &dumps)
  {
    DumpLines lines(file);
    std::string line;
    bool any = false;
    while (lines.next(line))
      {
        const std::vector<std::string> words = words_of(line);
        if (words.empty())
          continue;
        // Newer LAMMPS may write the units and the time before the timestep.
        if (words.size() == 2 && words[0] == "ITEM:" && (words[1] == "UNITS" || words[1] == "TIME"))
          {
            lines.next_words("the " + words[1] + " line");
            continue;
          }
        if (words.size() != 2 || words[0] != "ITEM:" || words[1] != "TIMESTEP")
          lines.fail(any ? "'ITEM: TIMESTEP' of the next timestep, or the end of the file"
                         : "'ITEM: TIMESTEP' (a LAMMPS text dump)");
        const std::size_t header_line = lines.line_number();
        std::int64_t step = 0, count = 0;
        const BlockHeader header = read_block_header(lines, step, count);
        if (header.kind == "ATOMS")
          read_atoms(lines, step, count, header.columns, header_line, dumps);
        else
          read_entries(lines, step, count, header.columns, contact_columns, header_line, dumps);
        any = true;
      }
    if (!any)
      lines.fail("'ITEM: TIMESTEP' (a LAMMPS text dump)");
  }

  std::vector<fs::path> lammps_dump_files(const fs::path &folder, const std::string &pattern)
  {
    std::vector<fs::path> files;
    if (!fs::is_directory(folder))
      return files;
    for (const auto &entry : fs::directory_iterator(folder))
      if (entry.is_regular_file() &&
          ::fnmatch(pattern.c_str(), entry.path().filename().c_str(), 0) == 0)
        files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    return files;
  }

  namespace
  {
    /// The values a dump does not hold must be given.
    void require_drum_and_time_base(const LammpsDumpParameters &parameters, const fs::path &from)
    {
      auto require_given = [&](const std::string &name, double value) {
        if (!(value > 0))
          throw base::InputError("--from " + from.string() +
                                 " holds LAMMPS dumps: set LAMMPS dump/" + name + " (> 0; it is " +
                                 std::to_string(value) + "), which a dump does not hold");
      };
      require_given("Time step", parameters.time_step);
      require_given("Drum diameter", parameters.drum_diameter);
      require_given("Drum length", parameters.drum_length);
      require_given("Angular velocity", parameters.angular_velocity);
    }

    /// Every dump of @p files, the particle dumps in the order of their steps.
    LammpsDumps read_dump_files(const std::vector<fs::path> &files,
                                const LammpsDumpParameters &parameters, const fs::path &from,
                                base::ProgressReporter::Style progress)
    {
      if (files.empty())
        throw base::InputError("--from " + from.string() + ": no file matches LAMMPS dump/File " +
                               "pattern = " + parameters.file_pattern);
      LammpsDumps dumps;
      base::ProgressReporter reporter("Import: reading dumps",
                                      static_cast<std::int64_t>(files.size()), "files", std::cerr,
                                      progress);
      for (std::size_t f = 0; f < files.size(); ++f)
        {
          reporter.update(static_cast<std::int64_t>(f));
          read_lammps_dump(files[f], words_of(parameters.contact_columns), dumps);
        }
      reporter.update(static_cast<std::int64_t>(files.size()));
      reporter.finish();
      if (dumps.particles.empty())
        throw base::InputError("--from " + from.string() + ": the files matching " +
                               parameters.file_pattern +
                               " hold no particles ('ITEM: ATOMS' of a dump custom)");
      std::stable_sort(
          dumps.particles.begin(), dumps.particles.end(),
          [](const DumpedParticles &a, const DumpedParticles &b) { return a.step < b.step; });
      for (std::size_t s = 0; s + 1 < dumps.particles.size(); ++s)
        if (dumps.particles[s].step == dumps.particles[s + 1].step)
          throw base::InputError(where(dumps.particles[s + 1]) + ": a second dump of timestep " +
                                 std::to_string(dumps.particles[s].step) + " (first in " +
                                 where(dumps.particles[s]) + ")");
      return dumps;
    }

    /// The distinct diameters of @p first, as many as the case's size classes.
    std::vector<double> size_classes_of(const DumpedParticles &first,
                                        const nlohmann::json &case_parameters)
    {
      const std::vector<double> diameters = distinct_diameters(first.radius);
      const auto n_classes =
          case_value<std::int64_t>(case_parameters, "Sample", "Number of size classes", 0);
      if (static_cast<std::int64_t>(diameters.size()) == n_classes)
        return diameters;
      std::ostringstream listed;
      for (const double d : diameters)
        listed << (listed.tellp() > 0 ? ", " : "") << d;
      throw base::InputError(
          where(first) + " holds " + std::to_string(diameters.size()) + " distinct diameters (" +
          (diameters.size() <= 12 ? listed.str() : "...") +
          " m), but the case has Sample/Number of size classes = " + std::to_string(n_classes) +
          ": set it to " + std::to_string(diameters.size()));
    }

    std::int64_t class_of(double radius, const std::vector<double> &diameters,
                          const DumpedParticles &block)
    {
      for (std::size_t k = 0; k < diameters.size(); ++k)
        if (std::abs(2 * radius - diameters[k]) <= 1e-3 * diameters[k])
          return static_cast<std::int64_t>(k);
      throw base::InputError(where(block) + ": a particle of diameter " +
                             std::to_string(2 * radius) +
                             " m, not one of the first dump's size classes");
    }

    /// Each particle dump in this project's frame, with its N_r and classes.
    std::vector<ImportedSnapshot> snapshots_of(const LammpsDumps &dumps,
                                               const LammpsDumpParameters &parameters,
                                               const FrameChange &frame,
                                               const std::vector<double> &diameters)
    {
      const DumpedParticles &first = dumps.particles.front();
      const double period = 2 * M_PI / parameters.angular_velocity;
      const double radius = 0.5 * parameters.drum_diameter;
      const double half_length = 0.5 * parameters.drum_length;
      std::vector<ImportedSnapshot> snapshots(dumps.particles.size());
      for (std::size_t s = 0; s < dumps.particles.size(); ++s)
        {
          const DumpedParticles &block = dumps.particles[s];
          if (block.id != first.id)
            throw base::InputError(where(block) + " holds " + std::to_string(block.id.size()) +
                                   " particles, not the same ids as the first dump " +
                                   where(first) + " (" + std::to_string(first.id.size()) +
                                   "): every dump must hold the same particles");
          ImportedSnapshot &snapshot = snapshots[s];
          snapshot.dump = &block;
          snapshot.rotations =
              (block.step - parameters.rotation_start_step) * parameters.time_step / period;
          for (std::size_t i = 0; i < block.id.size(); ++i)
            {
              const Vector3d x = frame.point(block.position[i]);
              // A particle outside the drum means a wrong axis, centre or size.
              if (std::hypot(x.x(), x.z()) > 1.01 * radius || std::abs(x.y()) > 1.01 * half_length)
                throw base::InputError(
                    where(block) + ": particle id " + std::to_string(block.id[i]) +
                    " lies outside the drum of LAMMPS dump/Drum diameter and Drum length about " +
                    "the Axis through the Drum centre; check those parameters");
              snapshot.size_class.push_back(class_of(block.radius[i], diameters, block));
              snapshot.position.push_back(x);
              snapshot.velocity.push_back(frame.vector(block.velocity[i]));
              snapshot.angular_velocity.push_back(frame.vector(block.angular_velocity[i]));
            }
        }
      return snapshots;
    }

    /// Each contact dump into the snapshot of its timestep (rows by id); the
    /// contact point, where the dump has none, on the line of centres at
    /// r_i / (r_i + r_j) of the way from i to j.
    void attach_contacts(const LammpsDumps &dumps, const FrameChange &frame,
                         std::vector<ImportedSnapshot> &snapshots)
    {
      const DumpedParticles &first = dumps.particles.front();
      std::unordered_map<std::int64_t, std::size_t> row_of;
      for (std::size_t i = 0; i < first.id.size(); ++i)
        row_of[first.id[i]] = i;
      std::map<std::int64_t, std::size_t> snapshot_of_step;
      for (std::size_t s = 0; s < snapshots.size(); ++s)
        snapshot_of_step[snapshots[s].dump->step] = s;

      for (const DumpedContacts &block : dumps.contacts)
        {
          const auto found = snapshot_of_step.find(block.step);
          if (found == snapshot_of_step.end())
            throw base::InputError(where(block) +
                                   ": contacts of a timestep that no particle dump holds");
          ImportedSnapshot &snapshot = snapshots[found->second];
          if (snapshot.has_contacts)
            throw base::InputError(where(block) + ": a second contact dump of timestep " +
                                   std::to_string(block.step));
          snapshot.has_contacts = true;
          for (std::size_t c = 0; c < block.first_id.size(); ++c)
            {
              const auto i = row_of.find(block.first_id[c]), j = row_of.find(block.second_id[c]);
              if (i == row_of.end() || j == row_of.end())
                throw base::InputError(where(block) + ": contact " + std::to_string(c + 1) +
                                       " names an id that the particle dump does not hold");
              const Vector3d &xi = snapshot.position[i->second];
              const Vector3d &xj = snapshot.position[j->second];
              const double ri = first.radius[i->second], rj = first.radius[j->second];
              snapshot.first.push_back(static_cast<std::int64_t>(i->second));
              snapshot.second.push_back(static_cast<std::int64_t>(j->second));
              snapshot.force.push_back(frame.vector(block.force[c]));
              snapshot.point.push_back(block.point.empty()
                                           ? Vector3d(xi + ri / (ri + rj) * (xj - xi))
                                           : frame.point(block.point[c]));
            }
        }
    }

    /// Writes the snapshots under @p destination: a dump J lags (J = 1 ...
    /// Output/Displacement lags) after the last snapshot is that snapshot's
    /// J-th lagged one, particles only, as the DEM stage writes them. Returns
    /// the report's list of snapshots.
    nlohmann::json write_snapshots(const std::vector<ImportedSnapshot> &snapshots,
                                   const nlohmann::json &case_parameters, double time_step,
                                   const fs::path &destination)
    {
      const double lag = case_value<double>(case_parameters, "Output", "Displacement lag", 0.0);
      const auto n_lags =
          lag > 0 ? case_value<std::int64_t>(case_parameters, "Output", "Displacement lags", 0) : 0;
      dem::remove_old_snapshots(destination / "snapshots");
      nlohmann::json written = nlohmann::json::array();
      std::map<std::string, int> per_rotation;
      std::string name;
      double snapshot_rotations = 0;
      std::int64_t lags_so_far = 0;
      for (const ImportedSnapshot &snapshot : snapshots)
        {
          const double time = snapshot.dump->step * time_step;
          const double angle = 2 * M_PI * snapshot.rotations;
          if (!name.empty() && lags_so_far < n_lags &&
              std::abs(snapshot.rotations - snapshot_rotations - (lags_so_far + 1) * lag) <
                  0.1 * lag)
            {
              const std::string file =
                  "snapshots/lagged/" + name + "_lag_" + std::to_string(++lags_so_far) + ".h5";
              ImportedSnapshot particles_only = snapshot;
              particles_only.first.clear();
              particles_only.second.clear();
              particles_only.point.clear();
              particles_only.force.clear();
              write_snapshot(destination / file, particles_only, time, angle);
              written.back()["lagged"].push_back(file);
              continue;
            }
          const std::string rotation = std::to_string(
              static_cast<std::int64_t>(std::max(0.0, std::floor(snapshot.rotations))));
          name = "rotation_" + rotation + "_" + std::to_string(per_rotation[rotation]++);
          snapshot_rotations = snapshot.rotations;
          lags_so_far = 0;
          const std::string file = "snapshots/" + name + ".h5";
          write_snapshot(destination / file, snapshot, time, angle);
          written.push_back(
              {{"file", file},
               {"source", where(*snapshot.dump)},
               {"step", snapshot.dump->step},
               {"rotations", snapshot.rotations},
               {"contacts", snapshot.has_contacts ? nlohmann::json(snapshot.first.size())
                                                  : nlohmann::json("none dumped")},
               {"lagged", nlohmann::json::array()}});
        }
      return written;
    }

    /// The size classes of the imported run: the first dump's diameters,
    /// counts and number fractions; each class stands for its own diameter.
    dem::SizeClasses imported_classes(const std::vector<double> &diameters,
                                      const ImportedSnapshot &first)
    {
      dem::SizeClasses classes;
      classes.diameter = diameters;
      classes.lower_edge = diameters;
      classes.count.assign(diameters.size(), 0);
      for (const std::int64_t k : first.size_class)
        ++classes.count[k];
      for (const std::int64_t count : classes.count)
        classes.number_fraction.push_back(static_cast<double>(count) / first.size_class.size());
      return classes;
    }

    /// The particles of @p snapshot as the observables read them (the mass
    /// is not among what they measure: unit density).
    dem::ParticleSet particles_of(const ImportedSnapshot &snapshot)
    {
      dem::ParticleSet particles;
      for (std::size_t i = 0; i < snapshot.position.size(); ++i)
        {
          particles.add(snapshot.position[i], snapshot.dump->radius[i], 1.0,
                        static_cast<std::int32_t>(snapshot.size_class[i]));
          particles.velocity.back() = snapshot.velocity[i];
          particles.angular_velocity.back() = snapshot.angular_velocity[i];
        }
      return particles;
    }

    /// The pair contacts of @p snapshot as dem::Simulation lists them: the
    /// dumped ones with their forces, or, where the timestep has no contact
    /// dump, the overlapping pairs (this engine's criterion of touching)
    /// without forces.
    std::vector<dem::Simulation::ContactRecord> contacts_of(const ImportedSnapshot &snapshot,
                                                            const dem::ParticleSet &particles)
    {
      std::vector<dem::Simulation::ContactRecord> contacts;
      auto add = [&](std::size_t i, std::size_t j, const Vector3d &point, const Vector3d &force) {
        contacts.push_back({static_cast<std::uint32_t>(i), static_cast<std::int32_t>(j), point,
                            force, particles.position[i] - particles.position[j]});
      };
      if (snapshot.has_contacts)
        for (std::size_t c = 0; c < snapshot.first.size(); ++c)
          add(snapshot.first[c], snapshot.second[c], snapshot.point[c], snapshot.force[c]);
      else
        for (const dem::ParticlePair &pair :
             dem::find_pairs_within(particles.position, particles.radius, 0.0))
          {
            const Vector3d &xi = particles.position[pair.first];
            const Vector3d &xj = particles.position[pair.second];
            const double ri = particles.radius[pair.first], rj = particles.radius[pair.second];
            if ((xi - xj).norm() < ri + rj)
              add(pair.first, pair.second, xi + ri / (ri + rj) * (xj - xi), Vector3d::Zero());
          }
      return contacts;
    }

    /// The seed's observables of the imported run with this engine's code
    /// (dem::DrumObservables), one sample per particle dump from the
    /// rotation's start on, zone D and the tracked particles fixed at the
    /// first of them; written beside the snapshots as the DEM stage writes
    /// them. Returns the "observables" section of the summary's "dem", or
    /// nothing when no dump follows the rotation's start.
    nlohmann::json measure_observables(const std::vector<ImportedSnapshot> &snapshots,
                                       const LammpsDumpParameters &parameters,
                                       const dem::ObservableParameters &observable_parameters,
                                       const dem::SizeClasses &classes, const fs::path &destination,
                                       base::ProgressReporter::Style progress)
    {
      std::vector<const ImportedSnapshot *> turning;
      for (const ImportedSnapshot &snapshot : snapshots)
        if (snapshot.rotations >= 0)
          turning.push_back(&snapshot);
      if (turning.empty())
        return nullptr;
      const double period = 2 * M_PI / parameters.angular_velocity;
      const dem::DrumGeometry geometry{parameters.drum_diameter, parameters.drum_length,
                                       parameters.angular_velocity, period};
      dem::DrumObservables observables(geometry, classes, observable_parameters,
                                       turning.back()->rotations);

      std::size_t with_forces = 0, in_window = 0;
      base::ProgressReporter reporter("Import: observables",
                                      static_cast<std::int64_t>(turning.size()), "dumps", std::cerr,
                                      progress);
      for (std::size_t t = 0; t < turning.size(); ++t)
        {
          reporter.update(static_cast<std::int64_t>(t));
          const ImportedSnapshot *snapshot = turning[t];
          const dem::ParticleSet particles = particles_of(*snapshot);
          if (snapshot == turning.front())
            observables.begin_turning(particles);
          observables.sample(particles, contacts_of(*snapshot, particles), snapshot->dump->step,
                             snapshot->dump->step * parameters.time_step, snapshot->rotations,
                             snapshot->has_contacts);
          if (snapshot->rotations >= observables.window_start())
            {
              ++in_window;
              with_forces += snapshot->has_contacts;
            }
        }
      reporter.update(static_cast<std::int64_t>(turning.size()));
      reporter.finish();
      observables.write_files(destination);
      nlohmann::json summary = observables_summary(observables);
      summary["samples"] = turning.size();
      summary["forces_and_stress_from"] =
          std::to_string(with_forces) + " of the window's " + std::to_string(in_window) +
          " dumps, those with a contact dump; pair contacts only (the walls' share is not dumped)";
      return summary;
    }

    /// The "dem" section of the imported run's summary.json, as the DEM
    /// stage's for what the later stages read.
    nlohmann::json dem_section(const LammpsDumpParameters &parameters,
                               const dem::SizeClasses &classes,
                               const std::vector<ImportedSnapshot> &snapshots)
    {
      nlohmann::json dem;
      dem["source"] = "LAMMPS dump";
      dem["particles"] = snapshots.front().size_class.size();
      dem["size_classes"] = {{"diameter_m", classes.diameter},
                             {"number_fraction", classes.number_fraction},
                             {"count", classes.count}};
      dem["drum"] = {{"diameter_m", parameters.drum_diameter},
                     {"length_m", parameters.drum_length},
                     {"angular_velocity_rad_per_s", parameters.angular_velocity},
                     {"period_s", 2 * M_PI / parameters.angular_velocity}};
      dem["time_step_s"] = parameters.time_step;
      dem["rotation_start_step"] = parameters.rotation_start_step;
      dem["steps"] = snapshots.back().dump->step;
      dem["rotations"] = snapshots.back().rotations;
      return dem;
    }
  } // namespace

  nlohmann::json import_lammps_dumps(const LammpsDumpParameters &parameters,
                                     const nlohmann::json &case_parameters, const fs::path &from,
                                     const fs::path &destination,
                                     const dem::ObservableParameters &observable_parameters,
                                     base::ProgressReporter::Style progress)
  {
    require_drum_and_time_base(parameters, from);
    const std::vector<fs::path> files = lammps_dump_files(from, parameters.file_pattern);
    const LammpsDumps dumps = read_dump_files(files, parameters, from, progress);
    const std::vector<double> diameters = size_classes_of(dumps.particles.front(), case_parameters);
    const FrameChange frame = frame_change(parameters);
    std::vector<ImportedSnapshot> snapshots = snapshots_of(dumps, parameters, frame, diameters);
    attach_contacts(dumps, frame, snapshots);
    const nlohmann::json written =
        write_snapshots(snapshots, case_parameters, parameters.time_step, destination);
    dem::write_particles_xdmf(destination);

    std::size_t n_contacts = 0;
    for (const nlohmann::json &snapshot : written)
      if (snapshot["contacts"].is_number())
        n_contacts += snapshot["contacts"].get<std::size_t>();
    std::vector<std::string> file_names;
    for (const fs::path &file : files)
      file_names.push_back(file.filename().string());
    const nlohmann::json report = {
        {"from", fs::absolute(from).string()},
        {"folder", fs::absolute(destination).string()},
        {"file_pattern", parameters.file_pattern},
        {"files", file_names},
        {"particle_timesteps", dumps.particles.size()},
        {"contact_timesteps", dumps.contacts.size()},
        {"snapshots", written},
        {"pair_contacts_in_snapshots", n_contacts},
        {"wall_contacts", "not read: the contact stress lacks the walls' share"},
        {"axis", base::to_string(dump_axis_names, parameters.axis)},
        {"drum_centre_m", {frame.centre.x(), frame.centre.y(), frame.centre.z()}},
        {"angular_velocity", dumps.particles.front().has_angular_velocity
                                 ? "from omegax omegay omegaz"
                                 : "not dumped: zero"}};

    const dem::SizeClasses classes = imported_classes(diameters, snapshots.front());
    nlohmann::json dem = dem_section(parameters, classes, snapshots);
    if (nlohmann::json observables = measure_observables(
            snapshots, parameters, observable_parameters, classes, destination, progress);
        !observables.is_null())
      dem["observables"] = std::move(observables);
    dem["import"] = report;
    const nlohmann::json summary = {{"case", "imported LAMMPS dumps"},
                                    {"mode", "import"},
                                    {"parameters", case_parameters},
                                    {"stages", {{"import", "done"}}},
                                    {"dem", dem}};
    base::write_text_file_atomically(destination / "summary.json",
                                     [&](std::ostream &out) { out << summary.dump(2) << '\n'; });
    return report;
  }
} // namespace coupling
