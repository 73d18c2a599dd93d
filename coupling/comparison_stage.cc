#include <coupling/comparison_stage.h>

#include <base/input_error.h>
#include <dem/drum_zones.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace coupling
{
  namespace fs = std::filesystem;

  namespace
  {
    /// "# rotations [1]" -> "rotations".
    std::string bare_name(std::string name)
    {
      name.erase(0, name.find_first_not_of("# "));
      if (const auto unit = name.find(" ["); unit != std::string::npos)
        name.erase(unit);
      name.erase(name.find_last_not_of(' ') + 1);
      return name;
    }

    double time_to_90_percent(const std::vector<double> &rotations,
                              const std::vector<double> &index)
    {
      const double start = index.front(), target = start + 0.9 * (index.back() - start);
      for (std::size_t i = 0; i < index.size(); ++i)
        if ((index.back() - start) * (index[i] - target) >= 0)
          return rotations[i];
      return rotations.back();
    }

    /// The rms of @p values about their least-squares line over the samples
    /// in [@p from, @p to]: the part of a series no smooth curve follows.
    double fluctuation_about_trend(const std::vector<double> &rotations,
                                   const std::vector<double> &values, double from, double to)
    {
      double n = 0, t = 0, v = 0, tt = 0, tv = 0;
      for (std::size_t i = 0; i < rotations.size(); ++i)
        if (rotations[i] >= from - 1e-9 && rotations[i] <= to + 1e-9)
          {
            n += 1;
            t += rotations[i];
            v += values[i];
            tt += rotations[i] * rotations[i];
            tv += rotations[i] * values[i];
          }
      if (n < 3)
        return NAN;
      const double slope = (n * tv - t * v) / (n * tt - t * t), intercept = (v - slope * t) / n;
      double squares = 0;
      for (std::size_t i = 0; i < rotations.size(); ++i)
        if (rotations[i] >= from - 1e-9 && rotations[i] <= to + 1e-9)
          squares += std::pow(values[i] - intercept - slope * rotations[i], 2);
      // n - 2 degrees of freedom: the line took two.
      return std::sqrt(squares / (n - 2));
    }
  } // namespace

  namespace
  {
    /// The number density of each node's classes and the node's position,
    /// as dem::BedZones reads a number density (the grid's cell area, the
    /// same at every node, cancels from every share).
    struct NumberField
    {
      std::vector<double> x, z;
      std::vector<std::vector<double>> density; // [node][class], per m^3 of solid

      /// The sum over the nodes of f(x, 0, z) sum_k class_weight[k] n_k.
      template <typename F>
      double number(F f, const std::vector<double> &class_weight) const
      {
        double total = 0;
        for (std::size_t node = 0; node < x.size(); ++node)
          {
            double n = 0;
            for (std::size_t k = 0; k < class_weight.size(); ++k)
              n += class_weight[k] * density[node][k];
            if (n > 0)
              total += n * f(x[node], 0.0, z[node]);
          }
        return total;
      }
    };

    NumberField number_field(const CoarseGrainedFields &fields,
                             const std::vector<double> &inverse_volume)
    {
      NumberField field;
      const Grid &grid = fields.grid;
      for (std::size_t node = 0; node < grid.n_nodes(); ++node)
        {
          field.x.push_back(grid.origin[0] + double(node / grid.n[1]) * grid.spacing);
          field.z.push_back(grid.origin[1] + double(node % grid.n[1]) * grid.spacing);
          std::vector<double> n(fields.n_classes);
          for (int k = 0; k < fields.n_classes; ++k)
            n[k] = fields.class_volume_fraction[node * fields.n_classes + k] * inverse_volume[k];
          field.density.push_back(n);
        }
      return field;
    }
  } // namespace

  ShareSeries field_share_series(const std::vector<CoarseGrainedFields> &snapshots,
                                 const std::vector<double> &rotations,
                                 const std::vector<double> &diameters)
  {
    const std::vector<double> inverse_volume = dem::numbers_per_solid_volume(diameters);
    ShareSeries series;
    double radius = -1;
    for (std::size_t s = 0; s < snapshots.size(); ++s)
      {
        const NumberField field = number_field(snapshots[s], inverse_volume);
        const dem::BedZones<NumberField> zones(field, diameters.size());
        // Zone D: the radius that holds half the bed in the first snapshot.
        if (radius < 0)
          radius = zones.radius_holding_half();
        series.rotations.push_back(rotations[s]);
        series.zone_d.push_back(zones.share_within(radius));
        series.radial_index.push_back(zones.radial_segregation_index());
      }
    return series;
  }

  double ShareSeries::at(const std::vector<double> &rotations, const std::vector<double> &values,
                         double at)
  {
    if (at <= rotations.front())
      return values.front();
    if (at >= rotations.back())
      return values.back();
    const auto upper = std::upper_bound(rotations.begin(), rotations.end(), at);
    const std::size_t i = upper - rotations.begin();
    const double share = (at - rotations[i - 1]) / (rotations[i] - rotations[i - 1]);
    return values[i - 1] + share * (values[i] - values[i - 1]);
  }

  namespace
  {
    /// One row of numbers of a series file. A cell that is not a number, or
    /// a row with fewer cells than the header names (a run cut off while
    /// writing it, a file cut short), is refused with the file, the line
    /// and the column, so that the user finds it.
    std::vector<double> parse_row(const std::string &line, const fs::path &csv,
                                  std::size_t line_number, const std::vector<std::string> &names)
    {
      const std::string where = csv.string() + ": line " + std::to_string(line_number);
      std::vector<double> values;
      std::istringstream row(line);
      for (std::string cell; std::getline(row, cell, ',');)
        {
          const std::string column =
              ", column " + std::to_string(values.size() + 1) +
              (values.size() < names.size() ? " (" + names[values.size()] + ")" : "");
          std::size_t used = 0;
          double value = 0;
          try
            {
              value = std::stod(cell, &used);
            }
          catch (const std::exception &)
            {
              used = 0;
            }
          if (used == 0 || cell.find_first_not_of(" \t\r", used) != std::string::npos)
            throw base::InputError(where + column + ": '" + cell + "' is not a number");
          values.push_back(value);
        }
      if (values.size() < names.size())
        throw base::InputError(where + ": " + std::to_string(values.size()) +
                               " values where the header names " + std::to_string(names.size()) +
                               " (a truncated row)");
      return values;
    }
  } // namespace

  ShareSeries read_share_series(const fs::path &csv)
  {
    std::ifstream in(csv);
    std::string header;
    if (!in || !std::getline(in, header))
      throw std::runtime_error(csv.string() + ": cannot read");
    std::vector<std::string> names;
    std::istringstream fields(header);
    for (std::string name; std::getline(fields, name, ',');)
      names.push_back(bare_name(name));
    auto find = [&](std::initializer_list<const char *> candidates) -> std::optional<std::size_t> {
      for (const char *candidate : candidates)
        if (const auto at = std::find(names.begin(), names.end(), candidate); at != names.end())
          return static_cast<std::size_t>(at - names.begin());
      return std::nullopt;
    };
    auto column = [&](std::initializer_list<const char *> candidates) {
      if (const auto at = find(candidates))
        return *at;
      throw std::runtime_error(csv.string() + ": no column " + *candidates.begin());
    };
    const std::size_t rotations = column({"rotations"}),
                      zone_d = column({"zone D", "zone_D_share"}),
                      radial = column({"radial segregation index", "radial_segregation_index"});
    const std::array<std::optional<std::size_t>, 3> axial{{find({"zone A", "zone_A_share"}),
                                                           find({"zone B", "zone_B_share"}),
                                                           find({"zone C", "zone_C_share"})}};
    const bool has_axial = axial[0] && axial[1] && axial[2];
    ShareSeries series;
    std::size_t line_number = 1;
    for (std::string line; std::getline(in, line);)
      {
        ++line_number;
        if (line.find_first_not_of(" \t\r") == std::string::npos)
          continue;
        const std::vector<double> values = parse_row(line, csv, line_number, names);
        series.rotations.push_back(values[rotations]);
        series.zone_d.push_back(values[zone_d]);
        series.radial_index.push_back(values[radial]);
        if (has_axial)
          series.axial_zones.push_back({{values[*axial[0]], values[*axial[1]], values[*axial[2]]}});
      }
    if (series.rotations.size() < 2)
      throw std::runtime_error(csv.string() + ": fewer than two rows");
    return series;
  }

  nlohmann::json compare_share_series(const ShareSeries &dem, const ShareSeries &continuum)
  {
    const double first = std::max(dem.rotations.front(), continuum.rotations.front());
    const double last = std::min(dem.rotations.back(), continuum.rotations.back());
    auto gain = [&](const ShareSeries &s) {
      return ShareSeries::at(s.rotations, s.zone_d, last) -
             ShareSeries::at(s.rotations, s.zone_d, first);
    };
    const double dem_gain = gain(dem), continuum_gain = gain(continuum);
    // The continuum's outputs within half a DEM sample of the common span.
    const double half_sample =
        0.5 * (dem.rotations.back() - dem.rotations.front()) / (dem.rotations.size() - 1);
    double squares = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < continuum.rotations.size(); ++i)
      if (continuum.rotations[i] >= first - half_sample &&
          continuum.rotations[i] <= last + half_sample)
        {
          const double d = continuum.radial_index[i] -
                           ShareSeries::at(dem.rotations, dem.radial_index, continuum.rotations[i]);
          squares += d * d;
          ++count;
        }
    const double dem_final = ShareSeries::at(dem.rotations, dem.radial_index, last);
    // The DEM's last sample sits anywhere in its fluctuation: the means
    // over the last quarter of the span measure where each run ends.
    const double window = last - 0.25 * (last - first);
    auto final_mean = [&](const std::vector<double> &rotations, const std::vector<double> &values) {
      double sum = 0;
      std::size_t n = 0;
      for (std::size_t i = 0; i < rotations.size(); ++i)
        if (rotations[i] >= window - 1e-9 && rotations[i] <= last + 1e-9)
          {
            sum += values[i];
            ++n;
          }
      return n > 0 ? sum / n : ShareSeries::at(rotations, values, last);
    };
    auto windowed_gain = [&](const ShareSeries &s) {
      return final_mean(s.rotations, s.zone_d) - ShareSeries::at(s.rotations, s.zone_d, first);
    };
    const double dem_windowed = windowed_gain(dem), continuum_windowed = windowed_gain(continuum);
    const double dem_final_mean = final_mean(dem.rotations, dem.radial_index);
    // A curve that follows the DEM's trend in the window exactly is still
    // this far from its samples: the floor of the L2 difference that the
    // size of the DEM sample sets.
    const double index_fluctuation =
        fluctuation_about_trend(dem.rotations, dem.radial_index, window, last);
    const double zone_d_fluctuation =
        fluctuation_about_trend(dem.rotations, dem.zone_d, window, last);
    nlohmann::json axial = "not compared: the continuum's zone shares have no zones A, B, C "
                           "(a 2-D continuum)";
    if (!dem.axial_zones.empty() && !continuum.axial_zones.empty())
      {
        axial = nlohmann::json::object();
        for (int zone = 0; zone < 3; ++zone)
          {
            auto values = [&](const ShareSeries &s) {
              std::vector<double> v;
              for (const auto &row : s.axial_zones)
                v.push_back(row[zone]);
              return v;
            };
            const std::vector<double> d = values(dem), c = values(continuum);
            auto gain_of = [&](const ShareSeries &s, const std::vector<double> &v) {
              return ShareSeries::at(s.rotations, v, last) - ShareSeries::at(s.rotations, v, first);
            };
            auto windowed_of = [&](const ShareSeries &s, const std::vector<double> &v) {
              return final_mean(s.rotations, v) - ShareSeries::at(s.rotations, v, first);
            };
            axial[std::string(1, char('A' + zone))] = {
                {"gain_dem", gain_of(dem, d)},
                {"gain_continuum", gain_of(continuum, c)},
                {"gain_windowed_dem", windowed_of(dem, d)},
                {"gain_windowed_continuum", windowed_of(continuum, c)},
                {"final_mean_dem", final_mean(dem.rotations, d)},
                {"final_mean_continuum", final_mean(continuum.rotations, c)}};
          }
      }
    return {{"from_rotations", first},
            {"to_rotations", last},
            {"zone_D_gain_dem", dem_gain},
            {"zone_D_gain_continuum", continuum_gain},
            {"zone_D_gain_relative_difference", continuum_gain / dem_gain - 1},
            {"radial_index_final_dem", dem_final},
            {"radial_index_final_continuum",
             ShareSeries::at(continuum.rotations, continuum.radial_index, last)},
            {"radial_index_relative_l2_difference",
             count > 0 ? std::sqrt(squares / count) / std::abs(dem_final) : NAN},
            {"final_window_from_rotations", window},
            {"zone_D_gain_windowed_dem", dem_windowed},
            {"zone_D_gain_windowed_continuum", continuum_windowed},
            {"zone_D_gain_windowed_relative_difference", continuum_windowed / dem_windowed - 1},
            {"radial_index_final_mean_dem", dem_final_mean},
            {"radial_index_final_mean_continuum",
             final_mean(continuum.rotations, continuum.radial_index)},
            {"radial_index_relative_l2_difference_to_final_mean",
             count > 0 ? std::sqrt(squares / count) / std::abs(dem_final_mean) : NAN},
            {"radial_index_fluctuation_dem", index_fluctuation},
            {"radial_index_relative_l2_floor", index_fluctuation / std::abs(dem_final_mean)},
            {"zone_D_fluctuation_dem", zone_d_fluctuation},
            {"axial_zones", axial},
            {"radial_index_time_to_90_percent_dem",
             time_to_90_percent(dem.rotations, dem.radial_index)},
            {"radial_index_time_to_90_percent_continuum",
             time_to_90_percent(continuum.rotations, continuum.radial_index)}};
  }
} // namespace coupling
