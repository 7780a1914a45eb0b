/* tapcell: the stepwall command (see stepwall.h); the mesh is in stepped_wall.cpp. */

#include "command_stepwall.h"

#include <stdio.h>

#include <map>
#include <string>

#include "comm.h"
#include "error.h"
#include "lammps.h"
#include "rank_zero_error.h"
#include "stepped_wall.h"

namespace tapcell {

namespace {

const char *const kKeywords[] = {"length", "height", "dp", "delta1", "delta2", "file"};

// The wall and its file from "keyword value" pairs, every keyword once.
SteppedWall parse_stepwall(int narg, char **arg, std::string &file)
{
  std::map<std::string, std::string> given;
  for (int k = 0; k < narg; k += 2) {
    const std::string keyword = arg[k];
    bool known = false;
    for (const char *name : kKeywords) known = known || keyword == name;
    if (!known) throw ArgumentError("unknown keyword '" + keyword + "'");
    if (k + 1 >= narg) throw ArgumentError("keyword '" + keyword + "' needs a value");
    if (!given.insert(std::make_pair(keyword, std::string(arg[k + 1]))).second)
      throw ArgumentError("keyword '" + keyword + "' given twice");
  }
  for (const char *name : kKeywords)
    if (!given.count(name)) throw ArgumentError(std::string("keyword '") + name + "' is missing");
  SteppedWall wall;
  wall.length = parse_number("length", given["length"]);
  wall.height = parse_number("height", given["height"]);
  wall.dp = parse_number("dp", given["dp"]);
  wall.delta_mid = parse_number("delta1", given["delta1"]);
  wall.delta_out = parse_number("delta2", given["delta2"]);
  check_stepped_wall(wall);
  file = given["file"];
  return wall;
}

// "" or what went wrong.
std::string write_whole(const std::string &path, const std::string &text)
{
  FILE *out = fopen(path.c_str(), "w");
  if (!out) return "cannot open " + path + " for writing";
  const bool written = fwrite(text.data(), 1, text.size(), out) == text.size();
  const bool closed = fclose(out) == 0;
  if (!written || !closed) {
    remove(path.c_str());
    return "writing " + path + " failed (no space left on the device?)";
  }
  return "";
}

}  // namespace

void stepwall_command(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg)
{
  std::string problem, file;
  try {
    const SteppedWall wall = parse_stepwall(narg, arg, file);
    if (lmp->comm->me == 0)
      problem = write_whole(file, ascii_stl(stepped_wall_triangles(wall), "stepped_wall"));
  } catch (const ArgumentError &e) {
    problem = std::string("Illegal stepwall command: ") + e.what();
  }
  end_on_rank_zero_problem(lmp, problem.empty() ? problem : "stepwall: " + problem);
}

}  // namespace tapcell
