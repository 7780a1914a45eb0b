/* tapcell: the geometry of `compute configgroups`, free of LIGGGHTS.

   A grain's local configuration is its ring of 6 in-plane (x-z) Voronoi neighbours
   in angular order, each on the same wall as the grain (S) or on the other (O).  Up
   to rotation, mirror and front/rear exchange there are 13 rings; the project
   numbers them and sorts them into the paper's groups a..e ("Introduction of
   configuration groups"):

     #  ring    group      #  ring    group
     1  OOOOOO  e          8  SOSOSO  b
     2  SOOOOO  c          9  SSSSOO  d
     3  SSOOOO  c         10  SSSOSO  d
     4  SOSOOO  a         11  SSOSSO  d
     5  SOOSOO  a         12  SSSSSO  e
     6  SSSOOO  c         13  SSSSSS  e
     7  SSOSOO  b
*/

#ifndef TAPCELL_CONFIG_GEOMETRY_H
#define TAPCELL_CONFIG_GEOMETRY_H

#include <vector>

namespace tapcell {

// Ring code: bit k is 1 when neighbour k (angular order) is on the centre's wall.
// The smallest code over the 6 rotations and their mirror images.
int canonical_ring(int code);

// Configuration number 1..13 of a ring code 0..63.
int configuration_of_ring(int code);

// Group 1..5 (a..e) of a configuration 1..13; 0 for 0 (unclassified).
int group_of_configuration(int configuration);

// A coordinate folded into the periodic cell [lo, lo + period).
double wrap_into_cell(double x, double lo, double period);

struct Point2 {
  double x, z;
};

// The Voronoi cell of the origin among candidate points (coordinates relative to
// the centre), built by clipping the square [-reach, reach]^2 with the bisector of
// every candidate.  It is `closed` when no side of the square is left and every
// vertex lies within reach/2 of the centre, so that no point farther than `reach`
// could change it.  `neighbours` are the candidates (indices) whose bisectors bound
// the cell with an edge longer than min_edge, counter-clockwise.
struct VoronoiCell {
  bool closed = false;
  double area = 0.0;
  std::vector<int> neighbours;
};

VoronoiCell voronoi_cell(const std::vector<Point2> &candidates, double reach,
                         double min_edge);

// A neighbour candidate of a centre: a grain within reach in the x-z plane, with its
// atom ID, its offset from the centre and its index in the grains given.
struct Candidate {
  int tag;
  double dx, dz;
  int index;
};

// The candidates of any centre among a set of grains (x-z positions and atom IDs),
// found through square bins of side `reach`.  They come sorted by atom ID (then dx,
// dz), so that the Voronoi arithmetic on them, and so the result, is the same
// whatever the order of the grains: on any number of ranks, where a grain may be a
// local or a ghost atom.
class CandidateFinder {
 public:
  CandidateFinder(const std::vector<Point2> &positions, const std::vector<int> &tags,
                  double reach);
  // Every grain j != centre with |r_j - r_centre| < reach.
  void find(int centre, std::vector<Candidate> &out) const;

 private:
  const std::vector<Point2> &positions_;
  const std::vector<int> &tags_;
  double reach_, xmin_, zmin_;
  int nbx_, nbz_;
  std::vector<int> head_, next_, bin_of_;
};

// The configuration (1..13) of a centre on wall `side` whose neighbours, in angular
// order, are on the walls `sides`; 0 unless there are exactly 6.
int classify(int side, const std::vector<int> &sides);

}  // namespace tapcell

#endif
