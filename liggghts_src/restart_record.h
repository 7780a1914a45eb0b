/* tapcell: the record fix tap keeps of each restart file it writes, free of LIGGGHTS.

   LIGGGHTS reads a truncated or corrupted restart file with messages that do not name it
   ("Invalid flag in header", "Did not assign all atoms correctly").  fix tap therefore
   writes beside every restart file FILE a one-line record FILE.check (its size, CRC-32
   and tap), and keeps the restart before it as FILE.previous; `check_cell` compares a
   resume's restart file with its record before `read_restart` reads it. */

#ifndef TAPCELL_RESTART_RECORD_H
#define TAPCELL_RESTART_RECORD_H

#include <stdint.h>

#include <string>

namespace tapcell {

struct RestartRecord {
  long long bytes = -1;     // -1: not read
  uint32_t crc32 = 0;       // CRC-32 (IEEE 802.3, as zlib and Python's zlib.crc32)
  long tap = -1;            // the last tap the restart file holds
};

// The standard CRC-32 of data, continuing from crc (0 to start).
uint32_t crc32_update(uint32_t crc, const unsigned char *data, size_t size);

// Size and CRC-32 of a file; false if it cannot be read.
bool measure_file(const std::string &path, RestartRecord &measured);

// "restart bytes 2412345 crc32 1a2b3c4d tap 25"
std::string record_line(const RestartRecord &record);
// false if text is not such a line.
bool parse_record_line(const std::string &text, RestartRecord &record);

// The record file of a restart file, and the name under which the restart before it is
// kept (restart files numbered with '*' keep their predecessors under their own names).
std::string record_path(const std::string &restart_file);
std::string previous_path(const std::string &restart_file);

// "" if restart_file is there and matches its record (or has no record but is not
// empty), else what is wrong with it (an unreadable record among it) and, when the previous restart is intact, how
// to resume from it.  Reads the files named.
std::string restart_problem(const std::string &restart_file);

// "" if restart_file has a record, else the warning a resume from it gives (a restart
// written by plain LIGGGHTS, or whose record was deleted, cannot be checked).  A record
// that is there but unreadable is a restart_problem.
std::string restart_unchecked(const std::string &restart_file);

// Writing a restart file NAME so that a kill or a full disk never leaves a damaged one
// in its place (rank 0's file steps; plain POSIX, no LIGGGHTS):
//   1. make_room_for(NAME): NAME.previous and its record go, their room is needed now;
//   2. LIGGGHTS writes partial_path(NAME);
//   3. seal_partial(NAME, tap, bytes of the NAME before): the partial file is whole and
//      gets its record beside it, or both are removed (false);
//   4. install_restart(NAME, bytes before): the old NAME stays as NAME.previous (a hard
//      link), the partial file and its record are renamed over NAME (false if not).
std::string restart_file_name(const std::string &pattern, long tap);   // '*' -> tap
std::string partial_path(const std::string &restart_file);
// Size of a file in bytes, -1 if it is not there.
double file_bytes(const std::string &path);
// Free bytes of the file system that holds path (a file or the folder it would be in);
// negative when that cannot be asked.
double available_bytes(const std::string &path);
void make_room_for(const std::string &restart_file);
// Whole: not empty, the file system not full after it, at least half the size of the
// restart before it (previous_bytes <= 0: none), and its record written.
bool seal_partial(const std::string &restart_file, long tap, double previous_bytes);
bool install_restart(const std::string &restart_file, double previous_bytes);

}  // namespace tapcell

#endif
