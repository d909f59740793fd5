#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "core/error.h"
#include "propagation/landcover_loss.h"
#include "support/test_support.h"

namespace skyrelay {
namespace {

const char* kHeader = "class_code,class_name,loss_db\n";

std::string table_csv(const std::string& rows) { return std::string("# comment\n") + kHeader + rows; }

const std::string kGoodRows =
    "0,water,0\n1,open,0\n2,sparse_vegetation,5\n3,dense_vegetation,12\n4,built_up,10\n";

TEST(LandcoverLoss, DefaultsAreTheDesignTable) {
  const LandcoverLossTable t;
  EXPECT_EQ(t.loss_for(0), 0.0);
  EXPECT_EQ(t.loss_for(1), 0.0);
  EXPECT_EQ(t.loss_for(2), 5.0);
  EXPECT_EQ(t.loss_for(3), 12.0);
  EXPECT_EQ(t.loss_for(4), 10.0);
  EXPECT_THROW((void)t.loss_for(5), InputError);
  EXPECT_THROW((void)t.loss_for(-1), InputError);
}

TEST(LandcoverLoss, AssetFileEqualsInCodeDefaults) {
  const auto path = test::source_dir() / "assets" / "landcover_loss.csv";
  EXPECT_EQ(load_landcover_loss_table(path), LandcoverLossTable{});
}

TEST(LandcoverLoss, LoaderOverridesDefaults) {
  const auto t = parse_landcover_loss_csv(
      table_csv("4,built_up,17.5\n0,water,0\n1,open,1\n2 , sparse_vegetation , 6\n3,dense_vegetation,20\r\n"),
      "mem.csv");
  EXPECT_EQ(t.loss_db, (std::array<double, 5>{0.0, 1.0, 6.0, 20.0, 17.5}));
  test::TempDir dir;
  {
    std::ofstream(dir / "t.csv") << table_csv(kGoodRows);
  }
  EXPECT_EQ(load_landcover_loss_table(dir / "t.csv"), LandcoverLossTable{});
  {  // as a spreadsheet saves it: a UTF-8 byte order mark first
    std::ofstream(dir / "bom.csv") << "\xEF\xBB\xBF" << table_csv(kGoodRows);
  }
  EXPECT_EQ(load_landcover_loss_table(dir / "bom.csv"), LandcoverLossTable{});
}

TEST(LandcoverLoss, RejectsBadCsv) {
  auto bad = [](const std::string& text) {
    EXPECT_THROW((void)parse_landcover_loss_csv(text, "bad.csv"), InputError) << text;
  };
  bad("");                                                     // no header
  bad("code,name,loss\n" + kGoodRows);                         // wrong header
  bad(table_csv("0,water,0\n1,open,0\n2,sparse_vegetation,5\n3,dense_vegetation,12\n"));  // missing
  bad(table_csv(kGoodRows + "4,built_up,10\n"));               // duplicate
  bad(table_csv("0,water,0\n1,open,0\n2,sparse_vegetation,5\n3,dense_vegetation,12\n4,urban,10\n"));
  bad(table_csv("0,water,0\n1,open,0\n2,sparse_vegetation,5\n3,dense_vegetation,nan\n4,built_up,10\n"));
  bad(table_csv("0,water,0\n1,open,-3\n2,sparse_vegetation,5\n3,dense_vegetation,12\n4,built_up,10\n"));
  bad(table_csv("0,water,0\n1,open,0\n2,sparse_vegetation,5dB\n3,dense_vegetation,12\n4,built_up,10\n"));
  bad(table_csv("0,water,0\n1,open,0\n2,sparse_vegetation,5\n3,dense_vegetation,12\n9,built_up,10\n"));
  bad(table_csv("0,water,0\n1.5,open,0\n2,sparse_vegetation,5\n3,dense_vegetation,12\n4,built_up,10\n"));
  bad(table_csv("0,water\n1,open,0\n2,sparse_vegetation,5\n3,dense_vegetation,12\n4,built_up,10\n"));
  bad(table_csv("0,water,0\n1,open,0\n2,sparse_vegetation,5\n3,dense_vegetation,120\n4,built_up,10\n"));
  EXPECT_THROW((void)load_landcover_loss_table("/nonexistent/landcover_loss.csv"), InputError);
}

TEST(LandcoverLoss, ErrorNamesFileAndLine) {
  try {
    (void)parse_landcover_loss_csv(std::string(kHeader) + "0,water,abc\n", "my_table.csv");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("my_table.csv:2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace skyrelay
