/* tapcell: reading the numbers of a style's arguments, free of LIGGGHTS. */

#include "style_arguments.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace tapcell {

double parse_number(const std::string &keyword, const std::string &text)
{
  const char *begin = text.c_str();
  char *end = nullptr;
  errno = 0;
  // Decimal only: strtod takes "0x1p-9" and "infinity", which LIGGGHTS's own
  // variables read otherwise (or not at all).
  if (text.find_first_not_of("0123456789+-.eE") != std::string::npos)
    throw ArgumentError("'" + keyword + "' expects a decimal number, got '" + text + "'");
  const double value = std::strtod(begin, &end);
  if (end == begin || *end != '\0' || errno == ERANGE || !std::isfinite(value))
    throw ArgumentError("'" + keyword + "' expects a number, got '" + text + "'");
  return value;
}

long parse_integer(const std::string &keyword, const std::string &text)
{
  const char *begin = text.c_str();
  char *end = nullptr;
  errno = 0;
  const long value = std::strtol(begin, &end, 10);
  if (end == begin || *end != '\0' || errno == ERANGE)
    throw ArgumentError("'" + keyword + "' expects an integer, got '" + text + "'");
  return value;
}

double positive_number(const std::string &keyword, const std::string &text)
{
  const double value = parse_number(keyword, text);
  if (!(value > 0.0)) throw ArgumentError("'" + keyword + "' must be > 0, got " + text);
  return value;
}

long positive_integer(const std::string &keyword, const std::string &text)
{
  const long value = parse_integer(keyword, text);
  if (value < 1) throw ArgumentError("'" + keyword + "' must be >= 1, got " + text);
  return value;
}

bool yes_no(const std::string &keyword, const std::string &text)
{
  if (text == "yes") return true;
  if (text == "no") return false;
  throw ArgumentError("'" + keyword + "' expects yes or no, got '" + text + "'");
}

}  // namespace tapcell
