/* tapcell: the stepwall command (the LIGGGHTS command of stepped_wall.h), the coupled
   deck's stepped rear wall.

   stepwall length L height H dp D delta1 D1 delta2 D2 file PATH

   Writes the mesh of stepped_wall.h (the narrow middle half's rear face and its two
   steps, lengths in m) to PATH as ASCII STL for fix mesh/surface.  A bad value, or a
   file that cannot be written whole, is an ERROR naming it. */

#ifndef TAPCELL_COMMAND_STEPWALL_H
#define TAPCELL_COMMAND_STEPWALL_H

namespace LAMMPS_NS {
class LAMMPS;
}

namespace tapcell {

void stepwall_command(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg);

}  // namespace tapcell

#endif
