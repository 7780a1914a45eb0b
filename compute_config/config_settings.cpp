/* tapcell: the arguments of `compute configgroups`, parsed without LIGGGHTS. */

#include "config_settings.h"

#include <cmath>
#include <cstdio>
#include <sstream>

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

namespace {

std::string number(double value)
{
  char text[32];
  snprintf(text, sizeof(text), "%g", value);
  return text;
}

void check_x(const std::string &keyword, const XRange &range, double xlo, double xhi)
{
  for (double x : {range.xlo, range.xhi})
    if (x < xlo || x > xhi)
      throw ConfigArgumentError("'" + keyword + "' " + number(range.xlo) + " " +
                                number(range.xhi) + " lies outside the box's x range " +
                                number(xlo) + " .. " + number(xhi));
}

}  // namespace

void check_against_box(const ConfigSettings &settings, double xlo, double xhi, double ylo,
                       double yhi)
{
  if (settings.yfront < ylo || settings.yrear > yhi)
    throw ConfigArgumentError("'walls' " + number(settings.yfront) + " " +
                              number(settings.yrear) + " lie outside the box's y range " +
                              number(ylo) + " .. " + number(yhi));
  for (const RearStep &step : settings.rear_steps) {
    check_x("rear", step.range, xlo, xhi);
    if (step.yrear <= settings.yfront || step.yrear > yhi)
      throw ConfigArgumentError("'rear' wall at y = " + number(step.yrear) +
                                " must lie between the front wall " + number(settings.yfront) +
                                " and the box's top " + number(yhi) + " in y");
  }
  for (const XRange &range : settings.xranges) check_x("xrange", range, xlo, xhi);
}

std::string VectorLayout::describe(int stripes, int ranges)
{
  std::ostringstream text;
  text << "configgroups size " << size(stripes, ranges) << " head " << kHead << " stripes "
       << stripes << " per_stripe " << kPerStripe << " ranges " << ranges << " per_range "
       << kPerRange << " classified " << kClassified << " rho_a " << kRho + 1 << " area_a "
       << kArea + 1 << " rear " << kRearFraction << " neither " << kTouchingNeither
       << " grains " << kGrains;
  return text.str();
}

}  // namespace tapcell
