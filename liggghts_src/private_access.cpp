/* tapcell: the explicit instantiations behind private_access.h.
   See private_access.h for why this is standard C++.  This must stay the only
   translation unit that instantiates Grab. */

#include "private_access.h"

namespace tapcell {
namespace access {

namespace {

// Each tag names one member and declares the friend that returns its pointer.
struct FixMapTag {
  typedef FixMap *LAMMPS_NS::Modify::*type;
  friend type member_pointer(FixMapTag);
};
struct ComputeMapTag {
  typedef ComputeMap *LAMMPS_NS::Modify::*type;
  friend type member_pointer(ComputeMapTag);
};
struct CommandMapTag {
  typedef CommandMap *LAMMPS_NS::Input::*type;
  friend type member_pointer(CommandMapTag);
};
struct DumpFilenameTag {
  typedef char *LAMMPS_NS::Dump::*type;
  friend type member_pointer(DumpFilenameTag);
};

// Instantiating Grab<Tag, &Class::member> defines member_pointer(Tag).
template <typename Tag, typename Tag::type Member>
struct Grab {
  friend typename Tag::type member_pointer(Tag) { return Member; }
};

}  // namespace

template struct Grab<FixMapTag, &LAMMPS_NS::Modify::fix_map>;
template struct Grab<ComputeMapTag, &LAMMPS_NS::Modify::compute_map>;
template struct Grab<CommandMapTag, &LAMMPS_NS::Input::command_map>;
template struct Grab<DumpFilenameTag, &LAMMPS_NS::Dump::filename>;

FixMap &fix_map(LAMMPS_NS::Modify *modify)
{
  return *(modify->*member_pointer(FixMapTag()));
}

ComputeMap &compute_map(LAMMPS_NS::Modify *modify)
{
  return *(modify->*member_pointer(ComputeMapTag()));
}

CommandMap &command_map(LAMMPS_NS::Input *input)
{
  return *(input->*member_pointer(CommandMapTag()));
}

const char *dump_filename(LAMMPS_NS::Dump *dump)
{
  return dump->*member_pointer(DumpFilenameTag());
}

}  // namespace access
}  // namespace tapcell
