/* tapcell: the checks of the decks' cell variables, free of LIGGGHTS (`check_cell`).

   A deck hands its variables to `check_cell` before it writes anything; a bad value
   ends the run with an ERROR that names the variable and its allowed range, a resumed
   run must ask for the cell its folder holds, and a fresh run does not overwrite one. */

#ifndef TAPCELL_CELL_CHECKS_H
#define TAPCELL_CELL_CHECKS_H

#include <map>
#include <string>
#include <vector>

#include "style_arguments.h"

namespace tapcell {

// KIND then NAME VALUE pairs, in the order given.
struct CellRequest {
  std::string kind;                                        // pure | coupled
  std::vector<std::pair<std::string, std::string> > values;
  std::string value(const std::string &name) const;        // "" if not given
};

// Parses "pure delta 0.3 dp 0.002 ...".  Throws ArgumentError for a name that is no
// deck variable of check_cell's or one given twice (what a value with a space makes).
CellRequest parse_cell_request(const std::vector<std::string> &args);

// Checks every value against its allowed range (delta, delta1 < delta2, dp, length,
// ngrains, energy, gravity, seed: a prime > 10000, fill, taps, dt, resume, overwrite,
// and where given youngs, poisson, restitution, friction, tangential_damping (on | off),
// density and the jam test's threshold, hold_time, sample_time, max_time).
// Throws ArgumentError: "deck variable 'seed' must be a prime > 10000, got 4".
void check_cell_values(const CellRequest &request);

// The line the deck writes to cell.txt: "cell KIND name value ..." for the variables
// that define the run: its cell, its realisation and its physics (dt, the contact and
// the jam test), not taps, out, resume, overwrite, restart_from.
std::string cell_line(const CellRequest &request);

// The largest dt check_cell takes, as fractions of the Rayleigh time and of the Hertz
// contact time of an impact at the lift speed sqrt(2 g energy d_p) (tap_logic's
// contact_times): beyond them the explicit integrator is not stable enough to trust,
// whatever the study.  The decks' 2e-5 s is 15.9 % and 6.3 % of them.
constexpr double kMaxDtOverRayleigh = 0.4;
constexpr double kMaxDtOverHertz = 0.2;

// Throws ArgumentError naming dt when it is beyond those margins (needs dp, gravity,
// energy, density, youngs, poisson; nothing is checked when one of the last three is
// not given).
void check_timestep_margin(const CellRequest &request);

// "" if the folder's cell.txt (its text) describes the requested run, else what
// differs ("delta 0.3 in the run, 0.2 asked"; "nothing in the run" for a variable its
// cell.txt does not record, but for tangential_damping: not recorded is LIGGGHTS'
// default, on).  A branch (a new run from another run's restart file)
// compares the cell and the realisation only: its physics may differ.
std::string cell_mismatch(const std::string &cell_file_text, const CellRequest &request,
                          bool branch = false);

bool is_prime(long long n);

}  // namespace tapcell

#endif
