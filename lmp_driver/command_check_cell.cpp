/* tapcell: the check_cell command (see check_cell.h). */

#include "command_check_cell.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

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

// The real path of a folder ("" if it is not there), so that out/r and ./out/r/ are
// the same folder.
std::string real_folder(const std::string &path)
{
  char *real = realpath(path.c_str(), NULL);
  if (!real) return "";
  const std::string out(real);
  free(real);
  return out;
}

// The run folder's lock: an advisory lock (flock) on OUT/.run.lock held for the rest of
// the process's life, so that it dies with the process whatever ends it.  Taken before
// the folder is read; the file names its holder only once the run may go on (a refused
// run leaves it as it was).  "" once held; else who holds it.
int held_lock = -1;

std::string lock_folder(const std::string &out)
{
  if (held_lock >= 0) return "";
  const std::string path = out + "/" + kRunLock;
  const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) return "cannot open " + path + " to lock the run folder: " + strerror(errno);
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    char holder[256] = {0};
    const ssize_t got = pread(fd, holder, sizeof(holder) - 1, 0);
    close(fd);
    std::string who = got > 0 ? std::string(holder, static_cast<size_t>(got)) : "";
    while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
    return out + " is in use by another run (" + (who.empty() ? "a process" : who) +
           "): wait for it to end or stop it; nothing was written";
  }
  held_lock = fd;
  return "";
}

std::string name_lock_holder(const std::string &out)
{
  char host[128] = "?";
  gethostname(host, sizeof(host) - 1);
  const std::string holder = "pid " + std::to_string(static_cast<long long>(getpid())) +
                             " on " + host + "\n";
  if (ftruncate(held_lock, 0) != 0 ||
      pwrite(held_lock, holder.data(), holder.size(), 0) != static_cast<ssize_t>(holder.size()))
    return "cannot write " + out + "/" + kRunLock + ": " + strerror(errno);
  return "";
}

// What a fresh or a resumed run would do to its folder ("" if all is well); locks the
// folder for the run's life and writes OUT/cell.txt when the run may go on and the
// folder has none.
std::string folder_problem(const CellRequest &request, std::string &warning)
{
  const std::string out = request.value("out");
  const bool exists = !real_folder(out).empty();
  if (exists) {
    const std::string busy = lock_folder(out);
    if (!busy.empty()) return busy;
  }
  bool has_cell = false, has_table = false;
  const std::string held = read_file(out + "/cell.txt", has_cell);
  read_file(out + "/taps.txt", has_table);
  if (request.value("resume") == "1") {
    const std::string source_folder = folder_of(request.value("restart_from"));
    const bool own = exists && real_folder(source_folder) == real_folder(out);
    // A run goes on from its own restart file only: another run's would splice two
    // realisations into one table.  A new folder may branch off another run.
    if ((has_cell || has_table) && !own)
      return "restart_from " + request.value("restart_from") + " is not in " + out +
             ", which holds a run: resuming it from another run's restart file would "
             "splice two realisations (branch into a new folder instead); nothing was "
             "written";
    // A branch compares with the cell.txt beside the restart file.
    std::string source = out, text = held;
    if (!has_cell) {
      source = source_folder;
      text = read_file(source + "/cell.txt", has_cell);
    }
    if (!has_cell)
      return "resume 1, but neither " + out + " nor " + source +
             " has a cell.txt: there is no run to continue";
    const std::string differences = cell_mismatch(text, request, !own);
    if (!differences.empty()) {
      // a cell.txt of a check_cell that recorded less (no physics) says "nothing"
      const std::string unrecorded =
          differences.find("nothing in the run") == std::string::npos
              ? ""
              : ": where its cell.txt records nothing, add 'NAME VALUE' to " + source +
                    "/cell.txt if the run was made at that value";
      return "cannot resume the run in " + source + " with other cell variables (" +
             differences + ")" + unrecorded + "; nothing was written";
    }
    const std::string damaged = restart_problem(request.value("restart_from"));
    if (!damaged.empty()) return damaged + "; nothing was written";
    warning = restart_unchecked(request.value("restart_from"));
  } else if (has_table && request.value("overwrite") != "1") {
    return out + " holds a run already (taps.txt): continue it with -var resume 1, or "
                 "start it again with -var overwrite 1";
  }
  if (!exists) {
    if (!make_folders(out)) return "cannot make the run folder " + out + ": " + strerror(errno);
    const std::string busy = lock_folder(out);
    if (!busy.empty()) return busy;
  }
  const std::string unnamed = name_lock_holder(out);
  if (!unnamed.empty()) return unnamed;
  if (request.value("resume") == "0" || !has_cell || held.empty()) {
    std::ofstream cell((out + "/cell.txt").c_str(), std::ios::trunc);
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
    std::string warning;
    if (lmp->comm->me == 0) {
      problem = folder_problem(request, warning);
      if (!warning.empty()) lmp->error->warning(FLERR, warning.c_str());
    }
  } catch (const ArgumentError &e) {
    problem = std::string("check_cell: ") + e.what();
  }
  end_on_rank_zero_problem(lmp, problem);
}

}  // namespace tapcell
