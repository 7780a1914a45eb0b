/* tapcell: the check_cell command (the LIGGGHTS command of cell_checks.h), the decks'
   guard before they write anything.

   check_cell pure|coupled name value ...   (the deck's cell and run variables)

   Ends the run with an ERROR naming the variable when a value is out of range, when
   another process holds the run folder, when a resumed run (resume 1) asks for
   another cell, realisation or physics than its folder holds (cell.txt), when a run
   folder would be resumed from a restart file outside it (two realisations spliced),
   or when a fresh run (resume 0) would overwrite a run (a taps.txt) without overwrite
   1.  A branch, a resume into a new folder from another run's restart file, is
   compared with the cell.txt beside that restart file, its physics left free.  Then it
   locks OUT (OUT/.run.lock, an flock held until the process ends, which names the
   process that holds it) and writes OUT/cell.txt (the folder made) for a fresh run,
   or where the folder has none.  The checks are in cell_checks.h; this is the
   LIGGGHTS glue. */

#ifndef TAPCELL_COMMAND_CHECK_CELL_H
#define TAPCELL_COMMAND_CHECK_CELL_H

namespace LAMMPS_NS {
class LAMMPS;
}

namespace tapcell {

// The lock file in a run folder.
constexpr const char *kRunLock = ".run.lock";

// Input's command creator signature: `check_cell` runs here.
void check_cell_command(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg);

}  // namespace tapcell

#endif
