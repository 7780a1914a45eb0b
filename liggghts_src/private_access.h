/* tapcell: a standard-conforming way to reach non-public members of LIGGGHTS 3.8.

   Modify::fix_map and Modify::compute_map are private (their only friend is
   `class Info`, which libliggghts already defines), Input::command_map and
   Dump::filename are protected.  The C++ standard exempts the template arguments of an *explicit
   instantiation* from access checking ([temp.explicit], C++11 14.7.2/12, C++17
   17.7.2/12), so an explicit instantiation may name &Modify::fix_map.  The template
   below stores that pointer-to-member in a friend function, which is then callable
   from ordinary code.  This is the only place in the project that uses the device.

   Layout note: nothing here depends on class layout; the pointer-to-member comes
   from the compiler with the library's own headers.  Never define
   SUPERQUADRIC_ACTIVE_FLAG or NONSPHERICAL_ACTIVE_FLAG: the Debian library was built
   without them and they change the layout of the classes we touch. */

#ifndef TAPCELL_PRIVATE_ACCESS_H
#define TAPCELL_PRIVATE_ACCESS_H

#include <map>
#include <string>

#include "dump.h"
#include "input.h"
#include "modify.h"

namespace tapcell {
namespace access {

// Same signatures as the private typedefs in modify.h / input.h.
typedef LAMMPS_NS::Fix *(*FixCreator)(LAMMPS_NS::LAMMPS *, int, char **);
typedef LAMMPS_NS::Compute *(*ComputeCreator)(LAMMPS_NS::LAMMPS *, int, int, char **);
typedef void (*CommandCreator)(LAMMPS_NS::LAMMPS *, int, char **);

typedef std::map<std::string, FixCreator> FixMap;
typedef std::map<std::string, ComputeCreator> ComputeMap;
typedef std::map<std::string, CommandCreator> CommandMap;

// The maps of the given instance; defined in private_access.cpp, the one file
// that holds the explicit instantiations.
FixMap &fix_map(LAMMPS_NS::Modify *modify);
ComputeMap &compute_map(LAMMPS_NS::Modify *modify);
CommandMap &command_map(LAMMPS_NS::Input *input);
// The file name a dump was given (fix tap drops a resumed run's abandoned frames).
const char *dump_filename(LAMMPS_NS::Dump *dump);

}  // namespace access
}  // namespace tapcell

#endif
