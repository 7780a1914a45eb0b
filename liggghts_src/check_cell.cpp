/* tapcell: the check_cell command (see check_cell.h). */

#include "check_cell.h"

#include <errno.h>
#include <sys/stat.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cell_checks.h"
#include "restart_record.h"
#include "comm.h"
#include "error.h"
#include "lammps.h"
#include "rank_zero_error.h"

namespace tapcell {

namespace {

std::string read_file(const std::string &path, bool &found)
{
  std::ifstream in(path.c_str());
  found = in.good();
  std::stringstream text;
  if (found) text << in.rdbuf();
  return text.str();
}

std::string folder_of(const std::string &path)
{
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

// mkdir -p
bool make_folders(const std::string &path)
{
  for (size_t at = 1; at <= path.size(); ++at) {
    if (at < path.size() && path[at] != '/') continue;
    const std::string part = path.substr(0, at);
    if (mkdir(part.c_str(), 0777) != 0 && errno != EEXIST) return false;
  }
  return true;
}

// What a fresh or a resumed run would do to its folder ("" if all is well); writes
// OUT/cell.txt when the run may go on and the folder has none.
std::string folder_problem(const CellRequest &request)
{
  const std::string out = request.value("out");
  bool has_cell = false, has_table = false;
  const std::string held = read_file(out + "/cell.txt", has_cell);
  read_file(out + "/taps.txt", has_table);
  if (request.value("resume") == "1") {
    // A resume from a restart file of another folder compares with that folder's cell.
    std::string source = out, text = held;
    if (!has_cell) {
      source = folder_of(request.value("restart_from"));
      text = read_file(source + "/cell.txt", has_cell);
    }
    if (!has_cell)
      return "resume 1, but neither " + out + " nor " + source +
             " has a cell.txt: there is no run to continue";
    const std::string differences = cell_mismatch(text, request);
    if (!differences.empty())
      return "cannot resume the run in " + source + " with other cell variables (" +
             differences + "); nothing was written";
    const std::string damaged = restart_problem(request.value("restart_from"));
    if (!damaged.empty()) return damaged + "; nothing was written";
  } else if (has_table && request.value("overwrite") != "1") {
    return out + " holds a run already (taps.txt): continue it with -var resume 1, or "
                 "start it again with -var overwrite 1";
  }
  if (request.value("resume") == "0" || !has_cell || held.empty()) {
    std::ofstream cell;
    if (make_folders(out)) cell.open((out + "/cell.txt").c_str(), std::ios::trunc);
    cell << cell_line(request) << "\n";
    cell.close();
    if (!cell) return "cannot write " + out + "/cell.txt";
  }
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
  end_on_rank_zero_problem(lmp, problem);
}

}  // namespace tapcell
