/* tapcell: the check_cell command (see check_cell.h). */

#include "check_cell.h"

#include <mpi.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cell_checks.h"
#include "comm.h"
#include "error.h"
#include "lammps.h"

namespace tapcell {

namespace {

// What a fresh or a resumed run would do to its folder; "" if all is well.
std::string folder_problem(const CellRequest &request)
{
  const std::string out = request.value("out");
  std::ifstream cell((out + "/cell.txt").c_str());
  const bool has_table = std::ifstream((out + "/taps.txt").c_str()).good();
  if (request.value("resume") == "1") {
    if (!cell.good())
      return "resume 1, but " + out + " has no cell.txt: there is no run to continue";
    std::stringstream text;
    text << cell.rdbuf();
    const std::string differences = cell_mismatch(text.str(), request);
    if (!differences.empty())
      return "cannot resume the run in " + out + " with other cell variables (" +
             differences + "); nothing was written";
    return "";
  }
  if (has_table && request.value("overwrite") != "1")
    return out + " holds a run already (taps.txt): continue it with -var resume 1, or "
                 "start it again with -var overwrite 1";
  return "";
}

}  // namespace

void check_cell_command(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg)
{
  std::vector<std::string> args(arg, arg + narg);
  std::string problem;
  try {
    const CellRequest request = parse_cell_request(args);
    check_cell_values(request);
    // Rank 0 reads the folder; every rank ends with the same message.
    if (lmp->comm->me == 0) problem = folder_problem(request);
  } catch (const ArgumentError &e) {
    problem = std::string("check_cell: ") + e.what();
  }
  int length = static_cast<int>(problem.size());
  MPI_Bcast(&length, 1, MPI_INT, 0, lmp->world);
  problem.resize(length);
  if (length > 0) MPI_Bcast(&problem[0], length, MPI_CHAR, 0, lmp->world);
  if (!problem.empty()) lmp->error->all(FLERR, problem.c_str());
}

}  // namespace tapcell
