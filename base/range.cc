#include <base/input_error.h>
#include <base/range.h>

#include <sstream>

namespace base
{
  std::string format_number(double value)
  {
    if (value == std::numeric_limits<double>::max())
      return "inf";
    std::ostringstream out;
    out << value;
    return out.str();
  }

  bool Range::contains(double value) const
  {
    const bool above = lower_open ? value > lower : value >= lower;
    const bool below = upper_open ? value < upper : value <= upper;
    return above && below;
  }

  std::string Range::to_string() const
  {
    const bool unbounded = upper == std::numeric_limits<double>::max();
    return (lower_open ? "(" : "[") + format_number(lower) + ", " + format_number(upper) +
           (upper_open || unbounded ? ")" : "]");
  }

  void require_in_range(const std::string &key, double value, const Range &range)
  {
    if (!range.contains(value))
      throw InputError(key + " = " + format_number(value) + " is outside the allowed range " +
                       range.to_string());
  }
} // namespace base
