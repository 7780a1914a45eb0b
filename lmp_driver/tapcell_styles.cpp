/* tapcell: registration of the project's styles with a LIGGGHTS 3.8 instance. */

#include "tapcell_styles.h"

#include "lammps.h"
#include "input.h"
#include "modify.h"
#include "private_access.h"

#include "command_check_cell.h"
#include "compute_configgroups.h"
#include "fix_tap.h"
#include "command_stepwall.h"

namespace tapcell {

namespace {

template <typename T>
LAMMPS_NS::Fix *create_fix(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg)
{
  return new T(lmp, narg, arg);
}

template <typename T>
LAMMPS_NS::Compute *create_compute(LAMMPS_NS::LAMMPS *lmp, int iarg, int narg, char **arg)
{
  return new T(lmp, iarg, narg, arg);
}

void add_styles_to_modify(LAMMPS_NS::Modify *modify)
{
  access::fix_map(modify)["tap"] = &create_fix<LAMMPS_NS::FixTap>;
  access::compute_map(modify)["configgroups"] = &create_compute<LAMMPS_NS::ComputeConfigGroups>;
}

// `clear` destroys Modify and builds a fresh one from the library's own style list,
// which lacks our styles.  A fix can only be defined once a box exists, and a box
// only comes from these commands, all of which are command styles (Input's
// command_map survives `clear`).  Wrapping them puts our styles back in time.
const char *const kBoxCommands[] = {"create_box", "read_data", "read_restart"};
const int kNumBoxCommands = sizeof(kBoxCommands) / sizeof(kBoxCommands[0]);
access::CommandCreator original_box_command[kNumBoxCommands];

template <int K>
void box_command_with_styles(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg)
{
  add_styles_to_modify(lmp->modify);
  original_box_command[K](lmp, narg, arg);
}

template <int K>
void wrap_box_command(access::CommandMap &commands)
{
  access::CommandMap::iterator it = commands.find(kBoxCommands[K]);
  if (it == commands.end() || it->second == &box_command_with_styles<K>) return;
  original_box_command[K] = it->second;
  it->second = &box_command_with_styles<K>;
}

}  // namespace

void register_tapcell_styles(LAMMPS_NS::LAMMPS *lmp)
{
  add_styles_to_modify(lmp->modify);
  access::CommandMap &commands = access::command_map(lmp->input);
  wrap_box_command<0>(commands);
  wrap_box_command<1>(commands);
  wrap_box_command<2>(commands);
  commands["check_cell"] = &check_cell_command;
  commands["stepwall"] = &stepwall_command;
}


}  // namespace tapcell
