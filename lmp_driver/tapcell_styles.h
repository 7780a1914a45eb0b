/* tapcell: registration of the project's styles with a LIGGGHTS 3.8 instance.

   Debian ships LIGGGHTS as a shared library whose Modify keeps its fix and compute
   style maps private, so a style cannot be added from outside by the usual
   style_fix.h rebuild.  register_tapcell_styles() inserts our creators into the
   maps of the instance's current Modify, and makes sure they are inserted again
   after the `clear` command (which destroys and recreates Modify). */

#ifndef TAPCELL_STYLES_H
#define TAPCELL_STYLES_H

namespace LAMMPS_NS {
class LAMMPS;
}

namespace tapcell {

// Adds `fix tap` (and the project's other styles) to lmp's Modify, and wraps the
// box-creating commands so that the styles are back after `clear`.
void register_tapcell_styles(LAMMPS_NS::LAMMPS *lmp);

}  // namespace tapcell

#endif
