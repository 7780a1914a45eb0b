/* tapcell: the arguments of `compute configgroups`, parsed without LIGGGHTS. */

#ifndef TAPCELL_CONFIG_SETTINGS_H
#define TAPCELL_CONFIG_SETTINGS_H

#include <string>
#include <vector>

#include "style_arguments.h"

namespace tapcell {

// Thrown by parse_config_arguments; the message names the offending argument.
typedef ArgumentError ConfigArgumentError;

// An interval of x; xlo > xhi means it wraps through the periodic boundary.
struct XRange {
  double xlo, xhi;
  bool contains(double x) const { return xlo <= xhi ? (x >= xlo && x < xhi) : (x >= xlo || x < xhi); }
};

struct RearStep {
  XRange range;
  double yrear;
};

struct ConfigSettings {
  bool have_walls = false;
  double yfront = 0.0, yrear = 0.0;   // m; default: the box's y bounds
  std::vector<RearStep> rear_steps;   // the rear wall elsewhere, per x-range
  double touch = 0.02;                // touching a wall: gap below this, d_p
  double reach = 2.5;                 // Voronoi candidates within this, d_p
  double min_edge = 1e-6;             // shorter Voronoi edges do not make neighbours, d_p
  int stripes = 9;                    // horizontal stripes (paper SM Sec. II)
  std::vector<XRange> xranges;        // per-range statistics
};

// Parses the arguments after "compute ID group configgroups".
ConfigSettings parse_config_arguments(const std::vector<std::string> &args);

// The settings against the simulation box (m): the walls inside its y range, every
// stepped rear wall between the front wall and the box's top in y, every x-range
// (and the x-range of a rear step) inside its x range.  Throws ConfigArgumentError
// naming the keyword; a wall outside the box would put every grain on one side.
void check_against_box(const ConfigSettings &settings, double xlo, double xhi, double ylo,
                       double yhi);

// Length of the global vector and where its parts start (0-based).
struct VectorLayout {
  // The head, 0-based: classified grains, rho a..e at kRho + g (g = 1..5), mean areas
  // at kArea + g, the rear and the touching-neither fractions, all grains.  A stripe
  // block is its classified count and rho a..e; a range block as the head's first 11.
  static const int kClassified = 0, kRho = 0, kArea = 5, kRearFraction = 11,
                   kTouchingNeither = 12, kGrains = 13;
  static const int kHead = 14;
  static const int kPerStripe = 6;
  static const int kPerRange = 11;
  static int size(int stripes, int ranges) { return kHead + kPerStripe * stripes + kPerRange * ranges; }
  static int stripe(int s) { return kHead + kPerStripe * s; }
  static int range(int stripes, int r) { return kHead + kPerStripe * stripes + kPerRange * r; }
  // The layout as 'key value' words, offsets 0-based (column c_ID[k] is offset k-1):
  // what fix tap writes into its table's header, so that no reader copies the numbers.
  static std::string describe(int stripes, int ranges);
};

}  // namespace tapcell

#endif
