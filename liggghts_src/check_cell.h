/* tapcell: the check_cell command, the decks' guard before they write anything.

   check_cell pure|coupled name value ...   (the deck's cell and run variables)

   Ends the run with an ERROR naming the variable when a value is out of range, when a
   resumed run (resume 1) asks for another cell than its folder holds, or when a fresh
   run (resume 0) would overwrite a run (a taps.txt) without overwrite 1.  A resume
   whose folder has no cell.txt (a restart_from in another folder) is compared with the
   cell.txt beside the restart file.  Then it writes OUT/cell.txt (the folder made) for
   a fresh run, or where the folder has none.  The checks are in cell_checks.h; this is
   the LIGGGHTS glue. */

#ifndef TAPCELL_CHECK_CELL_H
#define TAPCELL_CHECK_CELL_H

namespace LAMMPS_NS {
class LAMMPS;
}

namespace tapcell {

// Input's command creator signature: `check_cell` runs here.
void check_cell_command(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg);

}  // namespace tapcell

#endif
