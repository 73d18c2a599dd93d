#include <base/atomic_file.h>
#include <base/input_error.h>
#include <dem/lammps_data.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace dem
{
  namespace
  {
    /// The lines of a data file, blank and comment-only ones skipped, with
    /// their numbers for messages.
    class DataFileLines
    {
    public:
      explicit DataFileLines(const std::filesystem::path &file)
          : file(file)
          , in(file)
      {
        if (!in)
          throw base::InputError("cannot read LAMMPS data file " + file.string());
      }

      /// The first line, whatever it holds: LAMMPS skips it.
      std::string title()
      {
        std::string line;
        std::getline(in, line);
        line_number = 1;
        return line;
      }

      /// The next line with content, split into words before any '#'; what
      /// follows '#' goes to @p comment. False at the end of the file.
      bool next(std::vector<std::string> &words, std::string &comment)
      {
        std::string line;
        while (std::getline(in, line))
          {
            ++line_number;
            const std::size_t hash = line.find('#');
            comment = hash == std::string::npos ? "" : line.substr(hash + 1);
            std::istringstream text(line.substr(0, hash));
            words.assign(std::istream_iterator<std::string>(text),
                         std::istream_iterator<std::string>());
            if (!words.empty())
              {
                content = line;
                return true;
              }
          }
        content = "the end of the file";
        return false;
      }

      /// Throws InputError: at this line, @p expected was expected.
      [[noreturn]] void fail(const std::string &expected) const
      {
        throw base::InputError(file.string() + ":" + std::to_string(line_number) + ": expected " +
                               expected + ", found '" + content + "'");
      }

      /// The number of the line last read, from 1.
      std::int64_t number() const { return static_cast<std::int64_t>(line_number); }

    private:
      std::filesystem::path file;
      std::ifstream in;
      std::size_t line_number = 0;
      std::string content;
    };

    template <typename T>
    bool parse(const std::string &word, T &value)
    {
      return parse_number(word, value);
    }

    std::string trimmed(const std::string &text)
    {
      const auto first = text.find_first_not_of(" \t\r");
      return first == std::string::npos
                 ? ""
                 : text.substr(first, text.find_last_not_of(" \t\r") + 1 - first);
    }

    /// 0, 1, 2 for the box labels "xlo xhi", "ylo yhi", "zlo zhi"; -1 for others.
    int box_axis(const std::string &low, const std::string &high)
    {
      for (int axis = 0; axis < 3; ++axis)
        {
          const std::string name(1, char('x' + axis));
          if (low == name + "lo" && high == name + "hi")
            return axis;
        }
      return -1;
    }

    /// Reads header lines until the first section keyword, which is left
    /// in @p words and @p comment; false if the file ends before one.
    bool read_header(DataFileLines &lines, LammpsData &data, std::int64_t &n_atoms,
                     std::vector<std::string> &words, std::string &comment)
    {
      const char *expected =
          "a header line 'N atoms', 'M atom types' or 'LO HI xlo xhi' (or ylo yhi, zlo zhi)";
      bool has_atoms = false, has_types = false;
      bool has_bounds[3] = {false, false, false};
      double number;
      bool more;
      while ((more = lines.next(words, comment)) && parse(words[0], number))
        {
          std::int64_t count;
          double high;
          if (words.size() == 2 && words[1] == "atoms" && parse(words[0], count) && count >= 0)
            {
              n_atoms = count;
              has_atoms = true;
            }
          else if (words.size() == 3 && words[1] == "atom" && words[2] == "types" &&
                   parse(words[0], count) && count >= 1 && count <= INT32_MAX)
            {
              data.n_types = static_cast<std::int32_t>(count);
              has_types = true;
            }
          else if (words.size() == 4 && box_axis(words[2], words[3]) >= 0 &&
                   parse(words[1], high) && high > number)
            {
              const int axis = box_axis(words[2], words[3]);
              data.box_low[axis] = number;
              data.box_high[axis] = high;
              has_bounds[axis] = true;
            }
          else
            lines.fail(expected);
        }
      if (!has_atoms || !has_types || !has_bounds[0] || !has_bounds[1] || !has_bounds[2])
        lines.fail(std::string("a header with 'N atoms', 'M atom types' and the box (xlo xhi, ylo "
                               "yhi, zlo zhi) before the first section"));
      return more;
    }

    /// The Atoms section: `id type diameter density x y z [ix iy iz]`.
    void read_atoms(DataFileLines &lines, std::int64_t n_atoms, LammpsData &data,
                    std::unordered_map<std::int64_t, std::size_t> &index_of_id)
    {
      std::vector<std::string> words;
      std::string comment;
      const std::string format = ": 'id type diameter density x y z [ix iy iz]' with id > 0, 1 "
                                 "<= type <= " +
                                 std::to_string(data.n_types) + ", diameter > 0, density > 0";
      for (std::int64_t k = 0; k < n_atoms; ++k)
        {
          const std::string which = "atom " + std::to_string(k + 1) + " of " +
                                    std::to_string(n_atoms) + " in the Atoms section" + format;
          if (!lines.next(words, comment) || (words.size() != 7 && words.size() != 10))
            lines.fail(which);
          std::int64_t id, type, image;
          double diameter, density;
          Vector x;
          bool good = parse(words[0], id) && id > 0 && parse(words[1], type) && type >= 1 &&
                      type <= data.n_types && parse(words[2], diameter) && diameter > 0 &&
                      parse(words[3], density) && density > 0;
          for (int d = 0; d < 3; ++d)
            good = good && parse(words[4 + d], x[d]);
          for (std::size_t w = 7; w < words.size(); ++w)
            good = good && parse(words[w], image);
          if (!good)
            lines.fail(which);
          if (!index_of_id.emplace(id, data.particles.size()).second)
            lines.fail("a new id, not id " + std::to_string(id) + " a second time");
          data.add(id, static_cast<std::int32_t>(type), diameter, density, x, lines.number());
        }
    }

    /// The Velocities section: `id vx vy vz wx wy wz`, one line per atom.
    void read_velocities(DataFileLines &lines, std::int64_t n_atoms, LammpsData &data,
                         const std::unordered_map<std::int64_t, std::size_t> &index_of_id)
    {
      std::vector<std::string> words;
      std::string comment;
      std::vector<unsigned char> seen(data.particles.size(), 0);
      for (std::int64_t k = 0; k < n_atoms; ++k)
        {
          const std::string which = "velocity " + std::to_string(k + 1) + " of " +
                                    std::to_string(n_atoms) +
                                    " in the Velocities section: 'id vx vy vz wx wy wz'";
          if (!lines.next(words, comment) || words.size() != 7)
            lines.fail(which);
          std::int64_t id;
          double value[6];
          bool good = parse(words[0], id);
          for (int c = 0; c < 6; ++c)
            good = good && parse(words[1 + c], value[c]);
          if (!good)
            lines.fail(which);
          const auto found = index_of_id.find(id);
          if (found == index_of_id.end())
            lines.fail("the id of an atom of the Atoms section, not " + std::to_string(id));
          if (seen[found->second]++)
            lines.fail("one velocity per atom, not a second one of id " + std::to_string(id));
          data.particles.velocity[found->second] = Vector(value[0], value[1], value[2]);
          data.particles.angular_velocity[found->second] = Vector(value[3], value[4], value[5]);
        }
    }

    template <typename T>
    void permute(std::vector<T> &values, const std::vector<std::size_t> &order)
    {
      std::vector<T> reordered;
      reordered.reserve(order.size());
      for (const std::size_t i : order)
        reordered.push_back(values[i]);
      values = std::move(reordered);
    }
  } // namespace

  void LammpsData::add(std::int64_t atom_id, std::int32_t type, double diameter,
                       double atom_density, const Vector &x, std::int64_t file_line)
  {
    particles.add(x, 0.5 * diameter, atom_density, type - 1);
    id.push_back(atom_id);
    density.push_back(atom_density);
    line.push_back(file_line);
  }

  LammpsData read_lammps_data(const std::filesystem::path &file)
  {
    DataFileLines lines(file);
    LammpsData data;
    data.title = lines.title();
    std::int64_t n_atoms = 0;
    std::vector<std::string> words;
    std::string comment;
    bool more = read_header(lines, data, n_atoms, words, comment);

    std::unordered_map<std::int64_t, std::size_t> index_of_id;
    bool has_atoms = false, has_velocities = false;
    for (; more; more = lines.next(words, comment))
      {
        if (words.size() == 1 && words[0] == "Atoms" && !has_atoms)
          {
            if (!comment.empty() && trimmed(comment) != "granular")
              lines.fail("'Atoms' or 'Atoms # granular' (this reader knows atom_style granular "
                         "only)");
            read_atoms(lines, n_atoms, data, index_of_id);
            has_atoms = true;
          }
        else if (words.size() == 1 && words[0] == "Velocities" && has_atoms && !has_velocities)
          {
            read_velocities(lines, n_atoms, data, index_of_id);
            has_velocities = true;
          }
        else
          lines.fail(!has_atoms       ? "the section 'Atoms' (before any other)"
                     : has_velocities ? "the end of the file"
                                      : "the section 'Velocities' or the end of the file");
      }
    if (!has_atoms && n_atoms > 0)
      lines.fail("the Atoms section of the " + std::to_string(n_atoms) + " atoms");
    return data;
  }

  void write_lammps_data(const std::filesystem::path &file, const LammpsData &data)
  {
    const ParticleSet &p = data.particles;
    if (data.id.size() != p.size() || data.density.size() != p.size())
      throw std::invalid_argument("LammpsData: " + std::to_string(p.size()) + " particles, " +
                                  std::to_string(data.id.size()) + " ids and " +
                                  std::to_string(data.density.size()) + " densities");
    for (const std::int32_t size_class : p.size_class)
      if (size_class < 0 || size_class >= data.n_types)
        throw std::invalid_argument("LammpsData: size class " + std::to_string(size_class) +
                                    " is not an atom type of 1 ... " +
                                    std::to_string(data.n_types));
    base::write_text_file_atomically(file, [&](std::ostream &out) {
      out << (data.title.empty() ? "LAMMPS data file, atom_style granular" : data.title) << "\n\n"
          << p.size() << " atoms\n"
          << data.n_types << " atom types\n\n"
          << std::setprecision(17);
      for (int d = 0; d < 3; ++d)
        out << data.box_low[d] << ' ' << data.box_high[d] << ' ' << char('x' + d) << "lo "
            << char('x' + d) << "hi\n";
      out << "\nAtoms # granular\n\n";
      for (std::size_t i = 0; i < p.size(); ++i)
        out << data.id[i] << ' ' << p.size_class[i] + 1 << ' ' << 2 * p.radius[i] << ' '
            << data.density[i] << ' ' << p.position[i].x() << ' ' << p.position[i].y() << ' '
            << p.position[i].z() << '\n';
      out << "\nVelocities\n\n";
      for (std::size_t i = 0; i < p.size(); ++i)
        out << data.id[i] << ' ' << p.velocity[i].x() << ' ' << p.velocity[i].y() << ' '
            << p.velocity[i].z() << ' ' << p.angular_velocity[i].x() << ' '
            << p.angular_velocity[i].y() << ' ' << p.angular_velocity[i].z() << '\n';
    });
  }

  void sort_spatially(LammpsData &data)
  {
    ParticleSet &p = data.particles;
    if (p.size() == 0)
      return;
    const double cell = 2 * *std::max_element(p.radius.begin(), p.radius.end());
    Vector low = p.position[0], high = p.position[0];
    for (const Vector &x : p.position)
      {
        low = low.cwiseMin(x);
        high = high.cwiseMax(x);
      }
    const auto n_x = static_cast<std::uint64_t>((high.x() - low.x()) / cell) + 1;
    const auto n_y = static_cast<std::uint64_t>((high.y() - low.y()) / cell) + 1;
    std::vector<std::uint64_t> key(p.size());
    for (std::size_t i = 0; i < p.size(); ++i)
      {
        const Vector c = (p.position[i] - low) / cell;
        key[i] =
            (static_cast<std::uint64_t>(c.z()) * n_y + static_cast<std::uint64_t>(c.y())) * n_x +
            static_cast<std::uint64_t>(c.x());
      }
    std::vector<std::size_t> order(p.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return key[a] < key[b]; });

    permute(p.position, order);
    permute(p.velocity, order);
    permute(p.angular_velocity, order);
    permute(p.force, order);
    permute(p.torque, order);
    permute(p.radius, order);
    permute(p.mass, order);
    permute(p.inverse_mass, order);
    permute(p.inverse_inertia, order);
    permute(p.size_class, order);
    permute(data.id, order);
    permute(data.density, order);
    if (data.line.size() == p.size())
      permute(data.line, order);
  }
  bool parse_number(const std::string &word, double &value)
  {
    char *end = nullptr;
    errno = 0;
    value = std::strtod(word.c_str(), &end);
    return !word.empty() && end == word.c_str() + word.size() && errno == 0 && std::isfinite(value);
  }

  bool parse_number(const std::string &word, std::int64_t &value)
  {
    char *end = nullptr;
    errno = 0;
    value = std::strtoll(word.c_str(), &end, 10);
    return !word.empty() && end == word.c_str() + word.size() && errno == 0;
  }
} // namespace dem
