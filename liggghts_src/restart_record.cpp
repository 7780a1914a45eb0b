/* tapcell: records of restart files (see restart_record.h). */

#include "restart_record.h"

#include <stdio.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <vector>

namespace tapcell {

uint32_t crc32_update(uint32_t crc, const unsigned char *data, size_t size)
{
  static uint32_t table[256];
  static bool ready = false;
  if (!ready) {
    for (uint32_t n = 0; n < 256; ++n) {
      uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      table[n] = c;
    }
    ready = true;
  }
  crc = ~crc;
  for (size_t i = 0; i < size; ++i) crc = table[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

bool measure_file(const std::string &path, RestartRecord &measured)
{
  std::ifstream in(path.c_str(), std::ios::binary);
  if (!in.good()) return false;
  std::vector<char> block(1 << 16);
  measured.bytes = 0;
  measured.crc32 = 0;
  while (in) {
    in.read(&block[0], static_cast<std::streamsize>(block.size()));
    const std::streamsize got = in.gcount();
    if (got <= 0) break;
    measured.crc32 = crc32_update(measured.crc32,
                                  reinterpret_cast<const unsigned char *>(&block[0]),
                                  static_cast<size_t>(got));
    measured.bytes += got;
  }
  return !in.bad();
}

std::string record_line(const RestartRecord &record)
{
  char line[128];
  snprintf(line, sizeof(line), "restart bytes %lld crc32 %08x tap %ld", record.bytes,
           static_cast<unsigned>(record.crc32), record.tap);
  return line;
}

bool parse_record_line(const std::string &text, RestartRecord &record)
{
  std::istringstream in(text);
  std::string word, hex;
  RestartRecord parsed;
  if (!(in >> word) || word != "restart") return false;
  if (!(in >> word) || word != "bytes" || !(in >> parsed.bytes)) return false;
  if (!(in >> word) || word != "crc32" || !(in >> hex)) return false;
  if (!(in >> word) || word != "tap" || !(in >> parsed.tap)) return false;
  if (hex.empty() || hex.size() > 8 || hex.find_first_not_of("0123456789abcdef") != std::string::npos)
    return false;
  parsed.crc32 = static_cast<uint32_t>(std::stoul(hex, NULL, 16));
  if (parsed.bytes < 0 || (in >> word)) return false;
  record = parsed;
  return true;
}

std::string record_path(const std::string &restart_file) { return restart_file + ".check"; }

std::string previous_path(const std::string &restart_file)
{
  return restart_file.find('*') == std::string::npos ? restart_file + ".previous" : "";
}

namespace {

bool read_record(const std::string &path, RestartRecord &record)
{
  std::ifstream in(path.c_str());
  std::string line;
  return in.good() && std::getline(in, line) && parse_record_line(line, record);
}

bool matches(const RestartRecord &measured, const RestartRecord &record)
{
  return measured.bytes == record.bytes && measured.crc32 == record.crc32;
}

// "" if intact; what is wrong otherwise.  tap is set from the record when there is one.
std::string damage(const std::string &file, long &tap)
{
  RestartRecord measured;
  if (!measure_file(file, measured)) return "restart file " + file + " cannot be read";
  // A kill between fix tap's two renames leaves the new file with the record still
  // named after the partial file.
  RestartRecord record;
  bool recorded = false;
  const std::string candidates[2] = {record_path(file), record_path(file + ".partial")};
  for (int k = 0; k < 2; ++k) {
    RestartRecord candidate;
    if (!read_record(candidates[k], candidate)) continue;
    if (!recorded) record = candidate;
    recorded = true;
    if (matches(measured, candidate)) {
      tap = candidate.tap;
      return "";
    }
  }
  if (!recorded) {
    if (measured.bytes == 0) return "restart file " + file + " is empty (0 bytes)";
    std::ifstream there(record_path(file).c_str());
    if (there.good())
      return "the record " + record_path(file) + " of restart file " + file +
             " is unreadable (not 'restart bytes N crc32 HEX tap T'), so the restart "
             "cannot be checked: delete the record to resume from it unchecked";
    return "";
  }
  tap = record.tap;
  std::ostringstream what;
  what << "restart file " << file << " is damaged: " << measured.bytes << " bytes, CRC-32 "
       << std::hex << measured.crc32 << std::dec << ", but fix tap wrote " << record.bytes
       << " bytes, CRC-32 " << std::hex << record.crc32 << std::dec << " after tap "
       << record.tap << " (" << record_path(file) << ")";
  return what.str();
}

}  // namespace

std::string restart_unchecked(const std::string &restart_file)
{
  for (const std::string &path : {record_path(restart_file), record_path(restart_file + ".partial")}) {
    std::ifstream there(path.c_str());
    if (there.good()) return "";
  }
  return "restart file " + restart_file + " has no record (" + record_path(restart_file) +
         ") to check it against: resuming from it unchecked";
}

std::string restart_problem(const std::string &restart_file)
{
  long tap = -1;
  std::string problem = damage(restart_file, tap);
  if (problem.empty()) return "";
  const std::string previous = previous_path(restart_file);
  long previous_tap = -1;
  std::ifstream there(previous.c_str());
  if (!previous.empty() && there.good() && damage(previous, previous_tap).empty()) {
    std::ostringstream advice;
    advice << "; the previous restart " << previous;
    if (previous_tap >= 0) advice << " (after tap " << previous_tap << ")";
    advice << " is intact: resume from it with -var restart_from " << previous;
    problem += advice.str();
  } else {
    problem += "; no intact previous restart file is there";
  }
  return problem;
}

std::string restart_file_name(const std::string &pattern, long tap)
{
  std::string name = pattern;
  const size_t star = name.find('*');
  if (star != std::string::npos) name.replace(star, 1, std::to_string(tap));
  return name;
}

std::string partial_path(const std::string &restart_file)
{
  return restart_file + ".partial";
}

double file_bytes(const std::string &path)
{
  struct stat info;
  return stat(path.c_str(), &info) == 0 ? static_cast<double>(info.st_size) : -1.0;
}

double available_bytes(const std::string &path)
{
  const size_t slash = path.rfind('/');
  const std::string folder = slash == std::string::npos ? "." : path.substr(0, slash + 1);
  struct statvfs info;
  if (statvfs(folder.c_str(), &info) != 0) return -1.0;
  return static_cast<double>(info.f_bavail) * static_cast<double>(info.f_frsize);
}

void make_room_for(const std::string &restart_file)
{
  const std::string previous = previous_path(restart_file);
  if (previous.empty()) return;
  remove(previous.c_str());
  remove(record_path(previous).c_str());
}

bool seal_partial(const std::string &restart_file, long tap, double previous_bytes)
{
  const std::string partial = partial_path(restart_file);
  const double written = file_bytes(partial);
  // LIGGGHTS' WriteRestart does not check its writes: a file cut short by a full disk
  // is smaller than the one before it, or leaves no room behind it.
  bool whole = written > 0.0 && available_bytes(partial) != 0.0 &&
               (previous_bytes <= 0.0 || written >= 0.5 * previous_bytes);
  RestartRecord record;
  record.tap = tap;
  if (whole) whole = measure_file(partial, record) && record.bytes == written;
  if (whole) {
    FILE *out = fopen(record_path(partial).c_str(), "w");
    whole = out != NULL;
    if (out) {
      whole = fprintf(out, "%s\n", record_line(record).c_str()) > 0;
      whole = (fclose(out) == 0) && whole;
    }
  }
  if (!whole) {
    remove(partial.c_str());
    remove(record_path(partial).c_str());
  }
  return whole;
}

bool install_restart(const std::string &restart_file, double previous_bytes)
{
  const std::string partial = partial_path(restart_file);
  const std::string previous = previous_path(restart_file);
  // The old file stays as NAME.previous (a hard link: no copy, no extra write), in case
  // the new one is damaged later; where links are not possible there is none.
  if (!previous.empty() && previous_bytes > 0.0 &&
      link(restart_file.c_str(), previous.c_str()) == 0)
    link(record_path(restart_file).c_str(), record_path(previous).c_str());
  if (rename(partial.c_str(), restart_file.c_str()) != 0) return false;
  rename(record_path(partial).c_str(), record_path(restart_file).c_str());
  return true;
}

}  // namespace tapcell
