/* tapcell: the arguments of `compute configgroups`, parsed without LIGGGHTS. */

#include "config_settings.h"

#include <cmath>

namespace tapcell {

ConfigSettings parse_config_arguments(const std::vector<std::string> &args)
{
  ConfigSettings s;
  size_t i = 0;
  auto take = [&](const std::string &keyword, size_t count) {
    if (i + count >= args.size())
      throw ConfigArgumentError("'" + keyword + "' needs " + std::to_string(count) +
                                " value(s)");
    std::vector<std::string> values(args.begin() + i + 1, args.begin() + i + 1 + count);
    i += count;
    return values;
  };
  for (; i < args.size(); ++i) {
    const std::string keyword = args[i];
    if (keyword == "walls") {
      std::vector<std::string> v = take(keyword, 2);
      s.yfront = parse_number(keyword, v[0]);
      s.yrear = parse_number(keyword, v[1]);
      if (!(s.yrear > s.yfront))
        throw ConfigArgumentError("'walls' needs yfront < yrear, got " + v[0] + " " + v[1]);
      s.have_walls = true;
    } else if (keyword == "rear") {
      std::vector<std::string> v = take(keyword, 3);
      RearStep step{{parse_number(keyword, v[0]), parse_number(keyword, v[1])}, parse_number(keyword, v[2])};
      if (step.range.xlo == step.range.xhi)
        throw ConfigArgumentError("'rear' needs xlo != xhi");
      s.rear_steps.push_back(step);
    } else if (keyword == "touch") {
      s.touch = positive_number(keyword, take(keyword, 1)[0]);
    } else if (keyword == "reach") {
      s.reach = positive_number(keyword, take(keyword, 1)[0]);
      if (s.reach < 1.5) throw ConfigArgumentError("'reach' must be >= 1.5 d_p");
    } else if (keyword == "min_edge") {
      s.min_edge = positive_number(keyword, take(keyword, 1)[0]);
    } else if (keyword == "stripes") {
      const double n = parse_number(keyword, take(keyword, 1)[0]);
      if (n < 1 || n != std::floor(n) || n > 1000)
        throw ConfigArgumentError("'stripes' must be an integer from 1 to 1000");
      s.stripes = static_cast<int>(n);
    } else if (keyword == "xrange") {
      std::vector<std::string> v = take(keyword, 2);
      XRange r{parse_number(keyword, v[0]), parse_number(keyword, v[1])};
      if (r.xlo == r.xhi) throw ConfigArgumentError("'xrange' needs xlo != xhi");
      s.xranges.push_back(r);
    } else {
      throw ConfigArgumentError("unknown keyword '" + keyword + "'");
    }
  }
  return s;
}

}  // namespace tapcell
