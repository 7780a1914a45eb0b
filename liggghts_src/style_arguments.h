/* tapcell: reading the numbers of a style's arguments, free of LIGGGHTS.  The
   messages name the keyword, so that the style's ERROR line names the bad argument. */

#ifndef TAPCELL_STYLE_ARGUMENTS_H
#define TAPCELL_STYLE_ARGUMENTS_H

#include <stdexcept>
#include <string>

namespace tapcell {

// The thin-cell regime: a width W = (1 + delta) d_p with 0 < delta < kDeltaMax keeps
// the grains in one layer (the paper; tapcell.theory.model.DELTA_MAX in Python).
constexpr double kDeltaMax = 0.45;

// A bad argument of a style; the message names it.
class ArgumentError : public std::runtime_error {
 public:
  explicit ArgumentError(const std::string &what) : std::runtime_error(what) {}
};

double parse_number(const std::string &keyword, const std::string &text);     // finite
long parse_integer(const std::string &keyword, const std::string &text);
double positive_number(const std::string &keyword, const std::string &text);  // > 0
long positive_integer(const std::string &keyword, const std::string &text);   // >= 1
bool yes_no(const std::string &keyword, const std::string &text);

}  // namespace tapcell

#endif
