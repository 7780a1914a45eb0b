/* tapcell: rank 0's problem as an ERROR on every rank (see rank_zero_error.h). */

#include "rank_zero_error.h"

#include <mpi.h>

#include "error.h"
#include "lammps.h"

namespace tapcell {

void end_on_rank_zero_problem(LAMMPS_NS::LAMMPS *lmp, std::string problem)
{
  int length = static_cast<int>(problem.size());
  MPI_Bcast(&length, 1, MPI_INT, 0, lmp->world);
  problem.resize(length);
  if (length > 0) MPI_Bcast(&problem[0], length, MPI_CHAR, 0, lmp->world);
  if (!problem.empty()) lmp->error->all(FLERR, problem.c_str());
}

}  // namespace tapcell
