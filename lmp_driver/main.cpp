/* tapcell: the `lmp` driver.  It does what LIGGGHTS's own main does (MPI, one
   LAMMPS instance, the input script), after registering the project's styles. */

#include <mpi.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "input.h"
#include "lammps.h"
#include "signal_handling.h"
#include "universe.h"

#include "tapcell_styles.h"

using namespace LAMMPS_NS;

int main(int argc, char **argv)
{
  // Ctrl-C and Open MPI's SIGTERM ask LIGGGHTS to stop cleanly, as in its own main.
  struct sigaction quit_action;
  memset(&quit_action, 0, sizeof(quit_action));
  quit_action.sa_handler = SignalHandler::int_handler;
  sigaction(SIGINT, &quit_action, NULL);
  sigaction(SIGTERM, &quit_action, NULL);
  struct sigaction restart_action;
  memset(&restart_action, 0, sizeof(restart_action));
  restart_action.sa_handler = SignalHandler::usr1_handler;
  sigaction(SIGUSR1, &restart_action, NULL);

  // Error::all prints with fprintf and then calls MPI_Finalize and exit; when
  // stdout is a pipe the text can be lost on the way.  Line buffering makes every
  // ERROR line leave the process as soon as it is written.
  setvbuf(stdout, NULL, _IOLBF, 0);

  MPI_Init(&argc, &argv);
  LAMMPS *lammps = new LAMMPS(argc, argv, MPI_COMM_WORLD);
  // Error::all of the PUBLIC build appends a joke line built from a destroyed
  // std::string (error_special.h): undefined behaviour that prints garbage after
  // every ERROR line.  It is skipped when the version string lacks "PUBLIC".
  // The string keeps the library's format "Version NAME MAJOR.MINOR.PATCH", which
  // read_restart parses; the buffer has 100 characters to spare.
  strcpy(lammps->universe->version, "Version LIGGGHTS-Debian+tapcell 3.8.0");
  tapcell::register_tapcell_styles(lammps);
  lammps->input->file();
  delete lammps;
  MPI_Finalize();
  return 0;
}
