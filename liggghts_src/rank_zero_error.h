/* tapcell: an ERROR that rank 0 found, ended on every rank with the same message
   (for commands whose files only rank 0 reads or writes: check_cell, stepwall). */

#ifndef TAPCELL_RANK_ZERO_ERROR_H
#define TAPCELL_RANK_ZERO_ERROR_H

#include <string>

namespace LAMMPS_NS {
class LAMMPS;
}

namespace tapcell {

// Rank 0's problem ("" if none) sent to every rank; a non-empty one ends the run
// with LIGGGHTS' ERROR on all ranks.
void end_on_rank_zero_problem(LAMMPS_NS::LAMMPS *lmp, std::string problem);

}  // namespace tapcell

#endif
