// Unit tests of the restart records (restart_record.h): the CRC-32 against its standard
// check value, the record line, and what check_cell says of intact, truncated,
// corrupted and missing restart files, with and without a previous one.

#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

#include "restart_record.h"

using tapcell::RestartRecord;

namespace {

class RestartFiles : public ::testing::Test {
 protected:
  void SetUp() override
  {
    char name[] = "/tmp/tapcell_restart_XXXXXX";
    ASSERT_NE(mkdtemp(name), nullptr);
    folder_ = name;
    file_ = folder_ + "/tap.restart";
  }
  void TearDown() override { ASSERT_EQ(system(("rm -rf " + folder_).c_str()), 0); }

  // A restart file and its record, as fix tap leaves them.
  void write_restart(const std::string &path, const std::string &bytes, long tap)
  {
    std::ofstream(path.c_str(), std::ios::binary) << bytes;
    RestartRecord record;
    ASSERT_TRUE(tapcell::measure_file(path, record));
    record.tap = tap;
    std::ofstream(tapcell::record_path(path).c_str()) << tapcell::record_line(record) << "\n";
  }

  std::string folder_, file_;
};

}  // namespace

TEST(Crc32, StandardCheckValue)
{
  const std::string text = "123456789";
  EXPECT_EQ(tapcell::crc32_update(0, reinterpret_cast<const unsigned char *>(text.data()),
                                  text.size()),
            0xCBF43926u);
  // In two pieces the same as in one.
  uint32_t crc = tapcell::crc32_update(0, reinterpret_cast<const unsigned char *>("1234"), 4);
  crc = tapcell::crc32_update(crc, reinterpret_cast<const unsigned char *>("56789"), 5);
  EXPECT_EQ(crc, 0xCBF43926u);
}

TEST(RecordLine, RoundTripAndRejects)
{
  RestartRecord record;
  record.bytes = 2412345;
  record.crc32 = 0x0a2b3c4du;
  record.tap = 25;
  const std::string line = tapcell::record_line(record);
  EXPECT_EQ(line, "restart bytes 2412345 crc32 0a2b3c4d tap 25");
  RestartRecord back;
  ASSERT_TRUE(tapcell::parse_record_line(line, back));
  EXPECT_EQ(back.bytes, record.bytes);
  EXPECT_EQ(back.crc32, record.crc32);
  EXPECT_EQ(back.tap, record.tap);
  for (const char *bad : {"", "restart bytes 10 crc32 zz tap 1", "restart bytes -1 crc32 0 tap 1",
                          "restart bytes 10 crc32 0 tap 1 more", "bytes 10 crc32 0 tap 1"})
    EXPECT_FALSE(tapcell::parse_record_line(bad, back)) << bad;
}

TEST(Paths, PreviousOnlyForOneFileName)
{
  EXPECT_EQ(tapcell::record_path("out/tap.restart"), "out/tap.restart.check");
  EXPECT_EQ(tapcell::previous_path("out/tap.restart"), "out/tap.restart.previous");
  EXPECT_EQ(tapcell::previous_path("out/tap*.restart"), "");
}

TEST_F(RestartFiles, IntactFileHasNoProblem)
{
  write_restart(file_, std::string(5000, 'r'), 7);
  EXPECT_EQ(tapcell::restart_problem(file_), "");
}

TEST_F(RestartFiles, TruncatedFileIsNamedWithTheRecordedTap)
{
  write_restart(file_, std::string(5000, 'r'), 7);
  ASSERT_EQ(truncate(file_.c_str(), 1200), 0);
  const std::string problem = tapcell::restart_problem(file_);
  EXPECT_NE(problem.find("restart file " + file_ + " is damaged: 1200 bytes"), std::string::npos)
      << problem;
  EXPECT_NE(problem.find("fix tap wrote 5000 bytes"), std::string::npos) << problem;
  EXPECT_NE(problem.find("after tap 7"), std::string::npos) << problem;
  EXPECT_NE(problem.find("no intact previous restart"), std::string::npos) << problem;
}

TEST_F(RestartFiles, CorruptedByteOfTheSameSizeIsFound)
{
  std::string bytes(5000, 'r');
  write_restart(file_, bytes, 7);
  bytes[2500] = 'x';
  std::ofstream(file_.c_str(), std::ios::binary) << bytes;
  EXPECT_NE(tapcell::restart_problem(file_).find("is damaged: 5000 bytes"), std::string::npos);
}

TEST_F(RestartFiles, IntactPreviousIsOffered)
{
  write_restart(tapcell::previous_path(file_), std::string(4000, 'p'), 6);
  write_restart(file_, std::string(5000, 'r'), 7);
  ASSERT_EQ(truncate(file_.c_str(), 10), 0);
  const std::string problem = tapcell::restart_problem(file_);
  EXPECT_NE(problem.find("the previous restart " + file_ + ".previous (after tap 6) is intact: "
                         "resume from it with -var restart_from " + file_ + ".previous"),
            std::string::npos)
      << problem;
  // A damaged previous one is not offered.
  ASSERT_EQ(truncate(tapcell::previous_path(file_).c_str(), 10), 0);
  EXPECT_NE(tapcell::restart_problem(file_).find("no intact previous"), std::string::npos);
}

TEST_F(RestartFiles, RecordLeftUnderThePartialNameIsAccepted)
{
  // Killed between fix tap's renames: the new file is in place, its record still
  // carries the partial file's name, the old record is stale.
  write_restart(file_ + ".partial", std::string(5000, 'n'), 8);
  write_restart(file_, std::string(4000, 'o'), 7);
  ASSERT_EQ(rename((file_ + ".partial").c_str(), file_.c_str()), 0);
  EXPECT_EQ(tapcell::restart_problem(file_), "");
}

TEST_F(RestartFiles, MissingEmptyAndUnrecordedFiles)
{
  EXPECT_NE(tapcell::restart_problem(file_).find("cannot be read"), std::string::npos);
  std::ofstream(file_.c_str()) << "";
  EXPECT_NE(tapcell::restart_problem(file_).find("is empty"), std::string::npos);
  // A file without a record (plain LIGGGHTS's, or its record deleted) is read as it is,
  // with a warning that it is unchecked.
  std::ofstream(file_.c_str()) << "restart";
  EXPECT_EQ(tapcell::restart_problem(file_), "");
  EXPECT_NE(tapcell::restart_unchecked(file_).find("has no record (" + file_ +
                                                   ".check) to check it against"),
            std::string::npos);
}

TEST_F(RestartFiles, AnUnreadableRecordIsAProblemARecordedFileNoWarning)
{
  write_restart(file_, "restart bytes", 7);
  EXPECT_EQ(tapcell::restart_unchecked(file_), "");
  std::ofstream(tapcell::record_path(file_).c_str()) << "restart bytes twelve\n";
  const std::string problem = tapcell::restart_problem(file_);
  EXPECT_NE(problem.find("is unreadable"), std::string::npos) << problem;
  EXPECT_NE(problem.find("delete the record to resume from it unchecked"), std::string::npos);
  EXPECT_EQ(tapcell::restart_unchecked(file_), "");
}

// The file steps of writing a restart (make_room_for, seal_partial, install_restart), as
// fix tap takes them around LIGGGHTS' WriteRestart.

namespace {

std::string contents(const std::string &path)
{
  std::ifstream in(path.c_str(), std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

bool exists(const std::string &path) { return access(path.c_str(), F_OK) == 0; }

}  // namespace

TEST(RestartFileName, TheStarBecomesTheTap)
{
  EXPECT_EQ(tapcell::restart_file_name("out/tap.restart", 12), "out/tap.restart");
  EXPECT_EQ(tapcell::restart_file_name("out/tap.*.restart", 12), "out/tap.12.restart");
  EXPECT_EQ(tapcell::partial_path("out/tap.restart"), "out/tap.restart.partial");
}

TEST_F(RestartFiles, AWholePartialFileIsSealedWithItsRecordAndInstalled)
{
  write_restart(file_, std::string(4000, 'o'), 7);            // the restart before
  tapcell::make_room_for(file_);
  std::ofstream(tapcell::partial_path(file_).c_str(), std::ios::binary)
      << std::string(4100, 'n');                               // what LIGGGHTS wrote
  ASSERT_TRUE(tapcell::seal_partial(file_, 8, 4000.0));
  RestartRecord sealed, measured;
  std::ifstream record(tapcell::record_path(tapcell::partial_path(file_)).c_str());
  std::string line;
  ASSERT_TRUE(std::getline(record, line) && tapcell::parse_record_line(line, sealed));
  ASSERT_TRUE(tapcell::measure_file(tapcell::partial_path(file_), measured));
  EXPECT_EQ(sealed.tap, 8);
  EXPECT_EQ(sealed.bytes, 4100);
  EXPECT_EQ(sealed.crc32, measured.crc32);

  ASSERT_TRUE(tapcell::install_restart(file_, 4000.0));
  EXPECT_EQ(contents(file_), std::string(4100, 'n'));
  EXPECT_FALSE(exists(tapcell::partial_path(file_)));
  EXPECT_EQ(tapcell::restart_problem(file_), "");
  // the restart before stays, with its own record, as the previous one
  const std::string previous = tapcell::previous_path(file_);
  EXPECT_EQ(contents(previous), std::string(4000, 'o'));
  EXPECT_EQ(tapcell::restart_problem(previous), "");
  // the next write first makes room: the previous copy and its record go
  tapcell::make_room_for(file_);
  EXPECT_FALSE(exists(previous));
  EXPECT_FALSE(exists(tapcell::record_path(previous)));
  EXPECT_TRUE(exists(file_));
}

TEST_F(RestartFiles, APartialFileCutShortOrEmptyIsRemovedAndTheOldOneKept)
{
  write_restart(file_, std::string(4000, 'o'), 7);
  const std::string partial = tapcell::partial_path(file_);
  std::ofstream(partial.c_str(), std::ios::binary) << std::string(1999, 'n');  // < half
  EXPECT_FALSE(tapcell::seal_partial(file_, 8, 4000.0));
  EXPECT_FALSE(exists(partial));
  EXPECT_FALSE(exists(tapcell::record_path(partial)));
  std::ofstream(partial.c_str(), std::ios::binary) << "";
  EXPECT_FALSE(tapcell::seal_partial(file_, 8, 4000.0));
  EXPECT_FALSE(exists(partial));
  EXPECT_FALSE(tapcell::seal_partial(file_, 8, 4000.0));      // none written at all
  EXPECT_EQ(contents(file_), std::string(4000, 'o'));
  EXPECT_EQ(tapcell::restart_problem(file_), "");
  // the first restart of a run has none before it to compare with
  std::ofstream(partial.c_str(), std::ios::binary) << "x";
  EXPECT_TRUE(tapcell::seal_partial(file_, 0, -1.0));
}

TEST_F(RestartFiles, InstallWithoutASealedFileFailsAndNumberedFilesAreNamedByTheirTap)
{
  EXPECT_FALSE(tapcell::install_restart(file_, -1.0));
  const std::string numbered = folder_ + "/tap.*.restart";
  const std::string name = tapcell::restart_file_name(numbered, 3);
  std::ofstream(tapcell::partial_path(name).c_str(), std::ios::binary) << "restart 3";
  ASSERT_TRUE(tapcell::seal_partial(name, 3, -1.0));
  ASSERT_TRUE(tapcell::install_restart(name, -1.0));
  EXPECT_EQ(tapcell::restart_problem(name), "");
  EXPECT_EQ(tapcell::file_bytes(name), 9.0);
  EXPECT_EQ(tapcell::file_bytes(folder_ + "/none"), -1.0);
  EXPECT_GT(tapcell::available_bytes(name), 0.0);
}
