#include <coupling/comparison_stage.h>

#include <algorithm>
#include <cmath>
#include <fstream>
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
  } // namespace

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
    auto column = [&](std::initializer_list<const char *> candidates) {
      for (const char *candidate : candidates)
        if (const auto at = std::find(names.begin(), names.end(), candidate); at != names.end())
          return static_cast<std::size_t>(at - names.begin());
      throw std::runtime_error(csv.string() + ": no column " + *candidates.begin());
    };
    const std::size_t rotations = column({"rotations"}),
                      zone_d = column({"zone D", "zone_D_share"}),
                      radial = column({"radial segregation index", "radial_segregation_index"});
    ShareSeries series;
    for (std::string line; std::getline(in, line);)
      {
        std::vector<double> values;
        std::istringstream row(line);
        for (std::string value; std::getline(row, value, ',');)
          values.push_back(std::stod(value));
        if (values.size() < names.size())
          continue;
        series.rotations.push_back(values[rotations]);
        series.zone_d.push_back(values[zone_d]);
        series.radial_index.push_back(values[radial]);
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
            {"radial_index_time_to_90_percent_dem",
             time_to_90_percent(dem.rotations, dem.radial_index)},
            {"radial_index_time_to_90_percent_continuum",
             time_to_90_percent(continuum.rotations, continuum.radial_index)}};
  }
} // namespace coupling
