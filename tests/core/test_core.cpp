#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include <cmath>
#include <fstream>
#include <limits>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/grid.h"
#include "core/hash.h"
#include "core/parse_text.h"
#include "core/units.h"
#include "support/test_support.h"

namespace skyrelay {
namespace {

TEST(GridSpec, CellFromItmRoundTripsCentres) {
  GridSpec g{.west_m = 1000, .north_m = 5000, .cell_m = 400, .cols = 3, .rows = 2};
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const Point2 p = g.itm_from_cell(c, r);
      auto cell = g.cell_from_itm(p.e_m, p.n_m);
      ASSERT_TRUE(cell.has_value());
      EXPECT_EQ(*cell, (CellIndex{c, r}));
    }
}

TEST(GridSpec, EdgesAndOutside) {
  GridSpec g{.west_m = 0, .north_m = 800, .cell_m = 400, .cols = 2, .rows = 2};
  EXPECT_EQ(*g.cell_from_itm(0.0, 800.0), (CellIndex{0, 0}));   // top-left corner belongs to (0,0)
  EXPECT_EQ(*g.cell_from_itm(400.0, 400.0), (CellIndex{1, 1}));
  EXPECT_FALSE(g.cell_from_itm(800.0, 400.0));  // right edge is outside
  EXPECT_FALSE(g.cell_from_itm(-0.001, 400.0));
  EXPECT_FALSE(g.cell_from_itm(100.0, 0.0));     // bottom edge is outside
  EXPECT_FALSE(g.cell_from_itm(std::nan(""), 100.0));
  EXPECT_DOUBLE_EQ(g.east_m(), 800.0);
  EXPECT_DOUBLE_EQ(g.south_m(), 0.0);
}

TEST(Errors, KeepTheWholeMessageWithControlCharactersEscaped) {
  using namespace std::string_literals;
  const InputError e("a.csv:1: got 'II*\0\x08\nend'"s);
  EXPECT_STREQ(e.what(), "a.csv:1: got 'II*\\x00\\x08\\x0aend'");  // not cut at the NUL, still one line
  EXPECT_EQ(escape_control_characters(e.what()), e.what());           // escaping twice changes nothing
  EXPECT_EQ(escape_control_characters("tab\there \x1b[31m\x7f"), "tab\\x09here \\x1b[31m\\x7f");
}

TEST(Errors, KeysAreShownUpToWhereTheyDiffer) {
  const std::string a(64, 'a');
  std::string b = a;
  EXPECT_EQ(distinguishing_prefix(a, b), 64u);  // equal keys: shown whole
  b[20] = 'b';
  EXPECT_EQ(distinguishing_prefix(a, b), 24u);
  b[3] = 'c';
  EXPECT_EQ(distinguishing_prefix(a, b), 12u);
}

TEST(Units, CurvatureDrop) {
  EXPECT_DOUBLE_EQ(curvature_drop_m(0.0, kStandardK), 0.0);
  EXPECT_DOUBLE_EQ(curvature_drop_m(10'000.0, std::numeric_limits<double>::infinity()), 0.0);
  // 10 km with k = 4/3: 1e8 / (2 * 4/3 * R) = 5.886 m
  EXPECT_NEAR(curvature_drop_m(10'000.0, kStandardK), 1e8 / (2 * kStandardK * kEarthRadius_m), 1e-12);
  EXPECT_NEAR(curvature_drop_m(10'000.0, kStandardK), 5.886, 0.001);
}

TEST(ParseText, FieldsKeepEmptiesAndTheMarkIsDroppedOnlyAtTheStart) {
  using V = std::vector<std::string_view>;
  EXPECT_EQ(split_fields("a,,b", ','), (V{"a", "", "b"}));
  EXPECT_EQ(split_fields("1,2,", ','), (V{"1", "2", ""}));
  EXPECT_EQ(split_fields("", ','), (V{""}));
  EXPECT_EQ(split_fields(" x ", ','), (V{" x "}));
  EXPECT_EQ(without_utf8_bom("\xEF\xBB\xBF" "code,class"), "code,class");
  EXPECT_EQ(without_utf8_bom("code\xEF\xBB\xBF"), "code\xEF\xBB\xBF");
}

TEST(ParseDecimal, TakesDecimalNumbersWholeAndNothingElse) {
  EXPECT_EQ(parse_decimal("42"), 42.0);
  EXPECT_EQ(parse_decimal("-1.5e3"), -1500.0);
  EXPECT_EQ(parse_decimal("+0.25"), 0.25);
  EXPECT_EQ(parse_decimal(".5"), 0.5);
  EXPECT_EQ(parse_decimal("1E-3"), 1e-3);
  EXPECT_EQ(parse_decimal(" 7\t"), 7.0);
  EXPECT_TRUE(std::isinf(*parse_decimal("inf")));
  EXPECT_TRUE(std::isnan(*parse_decimal("nan")));
  // std::stod takes all of these, or a prefix of them.
  for (const char* bad : {"", " ", "1 2", "0x10", "0x1p3", "1,", "12abc", "+-1", "++1", "+", "-", "1e", "1e400", "e5"})
    EXPECT_EQ(parse_decimal(bad), std::nullopt) << "'" << bad << "'";
}

TEST(Hash, KnownSha256) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  Sha256 h;
  h.update("a").update("bc");
  EXPECT_EQ(h.hex(), sha256_hex("abc"));
}

TEST(Hash, MissingFileIsInputError) {
  EXPECT_THROW(sha256_file_hex("/nonexistent/skyrelay/file"), InputError);
}

TEST(AtomicOutput, CommitRenamesAndAbandonLeavesNothing) {
  test::TempDir dir;
  const auto target = dir / "out.bin";
  {
    AtomicOutput out(target);
    std::ofstream(out.temp_path()) << "partial";
    // no commit: simulated failure
  }
  EXPECT_FALSE(std::filesystem::exists(target));
  EXPECT_TRUE(test::list_dir(dir.path()).empty());
  write_file_atomic(target, std::string("hello"));
  std::ifstream in(target);
  std::string s;
  in >> s;
  EXPECT_EQ(s, "hello");
  EXPECT_EQ(test::list_dir(dir.path()).size(), 1u);
}

TEST(AtomicOutput, AnInterruptRemovesTheOpenTemporaryFiles) {
  test::TempDir dir;
  for (const int sig : {SIGINT, SIGTERM}) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {  // a run interrupted while it writes two outputs, one already done
      write_file_atomic(dir / "done.bin", std::string("done"));
      AtomicOutput a(dir / "a.bin"), b(dir / "b.bin");
      std::ofstream(a.temp_path()) << "partial";
      std::ofstream(b.temp_path()) << "partial";
      ::raise(sig);
      ::_exit(0);  // not reached: the signal ends the process
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << "status " << status;
    const auto left = test::list_dir(dir.path());
    ASSERT_EQ(left.size(), 1u) << "temporary files left after signal " << sig;
    EXPECT_EQ(left[0], "done.bin");
  }
}

TEST(AtomicOutput, MissingDirectoryIsInputError) {
  EXPECT_THROW(AtomicOutput("/nonexistent/skyrelay/out.tif"), InputError);
}

TEST(AtomicOutput, WritesThroughASymbolicLinkAndRefusesADevice) {
  namespace fs = std::filesystem;
  test::TempDir dir;
  fs::create_directory(dir / "real");
  // A relative link to a file that does not exist yet, and a link to that link.
  fs::create_symlink("real/out.csv", dir / "link.csv");
  fs::create_symlink("link.csv", dir / "link2.csv");
  write_file_atomic(dir / "link2.csv", std::string("first"));
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir / "link.csv")));
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir / "link2.csv")));
  EXPECT_EQ(test::read_file_bytes(dir / "real" / "out.csv"), "first");
  write_file_atomic(dir / "link.csv", std::string("second"));  // replaces the target, keeps the link
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir / "link.csv")));
  EXPECT_EQ(test::read_file_bytes(dir / "link.csv"), "second");
  EXPECT_EQ(test::list_dir(dir / "real"), std::vector<std::string>{"out.csv"});
  // A character device (and /dev/stdout, whatever it points at when not a file) is refused.
  try {
    AtomicOutput out("/dev/null");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/null: output path is not a regular file"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
}

}  // namespace
}  // namespace skyrelay
