/* tapcell: the coupled cell's stepped rear wall as a triangle mesh, free of LIGGGHTS
   (written by the `stepwall` command for fix mesh/surface).

   The coupled cell (paper, "Coupling of two jammed subsystems") has width
   (1+delta_mid) d_p for L/4 <= x < 3L/4 and (1+delta_out) d_p elsewhere, periodic in x;
   the narrow half sits in the middle so that no step is on the periodic boundary.  The
   wide part's rear wall is a primitive plane at y = W_out (cheaper than a mesh); the
   mesh is the narrow part's rear face and the two step faces.  LIGGGHTS 3.8 aborts on
   elements with a tiny angle, so the long thin step faces are split along z, and the
   narrow face uses the same z nodes so that the mesh is conforming along the steps. */

#ifndef TAPCELL_STEPPED_WALL_H
#define TAPCELL_STEPPED_WALL_H

#include <array>
#include <string>
#include <vector>

#include "style_arguments.h"

namespace tapcell {

struct SteppedWall {
  double length = 0.0;      // L, m
  double height = 0.0;      // height of the mesh, m
  double dp = 0.0;          // grain diameter, m
  double delta_mid = 0.0;   // the narrow, middle half
  double delta_out = 0.0;   // the wide, outer half
};

typedef std::array<double, 3> Vertex;
typedef std::array<Vertex, 3> Triangle;

// Throws ArgumentError naming the bad value ("delta1 (0.3) must be smaller than ...").
void check_stepped_wall(const SteppedWall &wall);

// The triangles of the narrow rear face and the two step faces.  The z spacing keeps
// every step-face triangle's long side below max_aspect times its short one and is at
// most one diameter.
std::vector<Triangle> stepped_wall_triangles(const SteppedWall &wall, double max_aspect = 10.0);

// ASCII STL at full double precision ("solid NAME" ... "endsolid NAME").
std::string ascii_stl(const std::vector<Triangle> &triangles, const std::string &name);

double smallest_angle_degrees(const std::vector<Triangle> &triangles);

}  // namespace tapcell

#endif
