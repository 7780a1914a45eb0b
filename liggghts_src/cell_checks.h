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

// Parses "pure delta 0.3 dp 0.002 ...".  Throws ArgumentError.
CellRequest parse_cell_request(const std::vector<std::string> &args);

// Checks every value against its allowed range (delta, delta1 < delta2, dp, length,
// ngrains, energy, gravity, seed: a prime > 10000, fill, taps, dt, resume, overwrite).
// Throws ArgumentError: "deck variable 'seed' must be a prime > 10000, got 4".
void check_cell_values(const CellRequest &request);

// The line the deck writes to cell.txt: "cell KIND name value ..." for the variables
// that define the cell (not taps, dt, out, resume, overwrite).
std::string cell_line(const CellRequest &request);

// "" if the folder's cell.txt (its text) describes the requested cell, else what
// differs ("delta 0.3 in the run, 0.2 asked").
std::string cell_mismatch(const std::string &cell_file_text, const CellRequest &request);

bool is_prime(long long n);

}  // namespace tapcell

#endif
