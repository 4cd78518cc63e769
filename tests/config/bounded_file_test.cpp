#include "mergemu/config/bounded_file.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "mergemu/config/config.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/net_json.hpp"

namespace mergemu::config {
namespace {

namespace fs = std::filesystem;

class BoundedFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("bounded_file_test." + std::to_string(::getpid()) + "." +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& content) {
    const fs::path file = dir_ / name;
    std::ofstream(file, std::ios::binary) << content;
    return file.string();
  }

  // The message of the ConfigError `f` throws, or "(no error)".
  template <typename F>
  static std::string ErrorOf(F&& f) {
    try {
      f();
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "(no error)";
  }

  fs::path dir_;
};

// Error paths first: each kind of file that is not a regular file is refused by name, at once.
TEST_F(BoundedFileTest, CharacterDeviceIsRefusedByName) {
  EXPECT_EQ(ErrorOf([] { (void)ReadBoundedFile("config file", "/dev/zero", 1024); }),
            "config file = /dev/zero: expected a regular file (it is a character device)");
}

TEST_F(BoundedFileTest, DirectoryIsRefusedByName) {
  const std::string dir = dir_.string();
  EXPECT_EQ(ErrorOf([&] { (void)ReadBoundedFile("weights file", dir, 1024); }),
            "weights file = " + dir + ": expected a regular file (it is a directory)");
}

TEST_F(BoundedFileTest, FifoWithoutWriterIsRefusedWithoutBlocking) {
  const std::string fifo = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // Without O_NONBLOCK the open itself would wait for a writer forever.
  EXPECT_EQ(ErrorOf([&] { (void)ReadBoundedFile("config file", fifo, 1024); }),
            "config file = " + fifo + ": expected a regular file (it is a FIFO)");
  EXPECT_EQ(ErrorOf([&] { BoundedFileStream in("--input", fifo, 1024); }),
            "--input = " + fifo + ": expected a regular file (it is a FIFO)");
}

TEST_F(BoundedFileTest, MissingFileGivesTheSystemsReason) {
  const std::string file = (dir_ / "absent.json").string();
  EXPECT_EQ(ErrorOf([&] { (void)ReadBoundedFile("config file", file, 1024); }),
            "config file = " + file + ": expected a readable file (No such file or directory)");
}

TEST_F(BoundedFileTest, FileOverTheLimitNamesTheLimitAndItsSize) {
  const std::string file = Write("big.json", std::string(2049, ' '));
  EXPECT_EQ(
      ErrorOf([&] { (void)ReadBoundedFile("config file", file, 2048); }),
      "config file = " + file + ": expected a file of at most 2048 bytes (it has 2049 bytes)");
  EXPECT_EQ(ErrorOf([&] { BoundedFileStream in("data file", file, 2048); }),
            "data file = " + file + ": expected a file of at most 2048 bytes (it has 2049 bytes)");
}

TEST_F(BoundedFileTest, FileAtTheLimitIsReadWhole) {
  const std::string content(2048, 'x');
  EXPECT_EQ(ReadBoundedFile("config file", Write("exact", content), 2048), content);
  EXPECT_EQ(ReadBoundedFile("config file", Write("empty", ""), 2048), "");
}

TEST_F(BoundedFileTest, StreamReadsLinesOfARegularFile) {
  BoundedFileStream in("data file", Write("lines", "a\r\n\nlast"), 1024);
  std::string line;
  ASSERT_EQ(ReadLine(in, &line), LineRead::kLine);
  EXPECT_EQ(line, "a\r");  // The '\r' is the caller's to strip, as with std::getline.
  ASSERT_EQ(ReadLine(in, &line), LineRead::kLine);
  EXPECT_EQ(line, "");
  ASSERT_EQ(ReadLine(in, &line), LineRead::kLine);
  EXPECT_EQ(line, "last");
  EXPECT_EQ(ReadLine(in, &line), LineRead::kEnd);
}

TEST_F(BoundedFileTest, LineOverTheLimitStopsAtTheLimit) {
  std::istringstream in(std::string(100, '1') + "\nnext\n");
  std::string line;
  ASSERT_EQ(ReadLine(in, &line, 10), LineRead::kTooLong);
  EXPECT_EQ(line, std::string(10, '1'));
  std::istringstream exact(std::string(10, '1') + "\n");
  ASSERT_EQ(ReadLine(exact, &line, 10), LineRead::kLine);
  EXPECT_EQ(line.size(), 10U);
}

TEST_F(BoundedFileTest, ExcerptCutsLongTextOnACharacterBoundary) {
  EXPECT_EQ(Excerpt("short", 10), "short");
  EXPECT_EQ(Excerpt(std::string(1000, '9'), 8), "99999999... (1000 bytes)");
  // "\xC3\xA9" is one character (e-acute); a cut after its first byte backs up before it.
  EXPECT_EQ(Excerpt("abc\xC3\xA9zz", 4), "abc... (7 bytes)");
}

TEST_F(BoundedFileTest, ExcerptWritesControlBytesAsHex) {
  // A NUL or a line feed read from /dev/zero or a binary file must not reach the terminal raw.
  EXPECT_EQ(Excerpt(std::string("a\0b\nc\x7f", 6), 10), "a\\x00b\\x0ac\\x7f");
  EXPECT_EQ(Excerpt(std::string(50, '\0'), 2), "\\x00\\x00... (50 bytes)");
  EXPECT_EQ(Excerpt("caf\xC3\xA9", 10), "caf\xC3\xA9");  // UTF-8 stays as it is.
}

// Error paths of the JSON library's own messages: what a user reads of them.
TEST_F(BoundedFileTest, LibraryMessageDropsTheLibrarysPrefixAndKeepsWhatWasExpected) {
  const std::string parse =
      "[json.exception.parse_error.101] parse error at line 2848, column 11: syntax error while "
      "parsing array - unexpected end of input; expected '[', '{', or a literal";
  EXPECT_EQ(LibraryMessage(parse),
            "parse error at line 2848, column 11: syntax error while parsing array - unexpected "
            "end of input; expected '[', '{', or a literal");
}

TEST_F(BoundedFileTest, LibraryMessageCutsAQuotedTokenToItsStart) {
  const std::string overflow = "[json.exception.out_of_range.406] number overflow parsing '1" +
                               std::string(500'000, '0') + "'";
  EXPECT_EQ(LibraryMessage(overflow),
            "number overflow parsing '1" + std::string(31, '0') + "... (500001 bytes)'");
}

TEST_F(BoundedFileTest, LibraryMessageOverTheLimitKeepsItsStartAndItsEnd) {
  // Where (line, column) is at the start, what was found and expected at the end: both stay.
  const std::string long_context =
      "[json.exception.parse_error.101] parse error at line 7, "
      "column 3: syntax error while parsing " +
      std::string(300, 'x') +
      " - unexpected '}'; expected string "
      "literal";
  const std::string cut = LibraryMessage(long_context, 80);
  EXPECT_LE(cut.size(), 80U) << cut;
  EXPECT_EQ(cut.rfind("parse error at line 7, column 3: ", 0), 0U) << cut;
  EXPECT_NE(cut.find(" ... "), std::string::npos) << cut;
  EXPECT_NE(cut.find("unexpected '}'; expected string literal"), std::string::npos) << cut;
}

TEST_F(BoundedFileTest, LibraryMessageOfARealParseErrorNamesThePositionAndTheExpected) {
  const std::string file = Write("torn.json", "{\"run\": {\"duration_s\": 5,}}");
  EXPECT_EQ(ErrorOf([&] { (void)LoadConfig(file); }),
            "config file = " + file +
                ": expected valid JSON (parse error at line 1, column 26: syntax error while "
                "parsing object key - unexpected '}'; expected string literal)");
}

TEST_F(BoundedFileTest, FileTailReadsOnlyTheEndAndRefusesAFifo) {
  const std::string fifo = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  EXPECT_EQ(ErrorOf([&] { (void)ReadFileTail("stderr log", fifo, 16); }),
            "stderr log = " + fifo + ": expected a regular file (it is a FIFO)");
  const std::string log = Write("log", std::string(100'000, 'x') + "last line\n");
  EXPECT_EQ(ReadFileTail("stderr log", log, 12), "xxlast line\n");  // "last line\n" is 10.
  EXPECT_EQ(ReadFileTail("stderr log", Write("short", "ab"), 12), "ab");
}

TEST_F(BoundedFileTest, LineReaderNamesTheFileAndLineOfALineOverTheLimit) {
  const std::string file = Write("lines.csv", "a\nb\r\n" + std::string((1 << 20) + 1, 'c') + "\n");
  LineReader lines("data file", file, 1 << 30);
  std::string line;
  ASSERT_TRUE(lines.Next(&line));
  EXPECT_EQ(line, "a");
  ASSERT_TRUE(lines.Next(&line));
  EXPECT_EQ(line, "b\r");
  EXPECT_EQ(ErrorOf([&] { (void)lines.Next(&line); }),
            file + ":3 = " + std::string(40, 'c') +
                "...: expected a line of at most 1 MiB (1048576 bytes)");
}

TEST_F(BoundedFileTest, DescribeLimitGivesUnitAndBytes) {
  EXPECT_EQ(DescribeLimit(std::size_t{1} << 20), "1 MiB (1048576 bytes)");
  EXPECT_EQ(DescribeLimit(std::size_t{1} << 30), "1 GiB (1073741824 bytes)");
  EXPECT_EQ(DescribeLimit(1000), "1000 bytes");
}

// The loaders use it: the daemon's config, weights and data files.
TEST_F(BoundedFileTest, LoadersRefuseDevicesAndDirectoriesByName) {
  EXPECT_EQ(ErrorOf([] { (void)LoadConfig("/dev/zero"); }),
            "config file = /dev/zero: expected a regular file (it is a character device)");
  const std::string dir = dir_.string();
  EXPECT_EQ(ErrorOf([&] { (void)LoadNetFile(dir); }),
            "weights file = " + dir + ": expected a regular file (it is a directory)");
  EXPECT_EQ(ErrorOf([] { (void)LoadDistributions("/dev/zero"); }),
            "distributions file = /dev/zero: expected a regular file (it is a character device)");
}

TEST_F(BoundedFileTest, ConfigOverTheLimitIsRefusedBeforeParsing) {
  const std::string file = Write("huge.json", std::string(kConfigFileLimitBytes + 1, ' '));
  EXPECT_EQ(ErrorOf([&] { (void)LoadConfig(file); }),
            "config file = " + file +
                ": expected a file of at most 1 MiB (1048576 bytes) (it has " +
                std::to_string(kConfigFileLimitBytes + 1) + " bytes)");
}

TEST_F(BoundedFileTest, HugeNumberInAConfigIsQuotedShort) {
  // A 200 kB number: the JSON library's message quotes it whole; the error must not.
  const std::string file =
      Write("number.json", "{\"run\": {\"duration_s\": 1" + std::string(200'000, '0') + "}}");
  const std::string message = ErrorOf([&] { (void)LoadConfig(file); });
  EXPECT_NE(message.find("config file = " + file + ": expected valid JSON ("), std::string::npos)
      << message;
  EXPECT_EQ(message, "config file = " + file + ": expected valid JSON (number overflow parsing '1" +
                         std::string(31, '0') + "... (200001 bytes)')");
}

}  // namespace
}  // namespace mergemu::config
