// The shared config reader (core/config.h) and the provenance stamp (core/provenance.h)
// on a small config of their own, apart from any module's config.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/config.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/provenance.h"
#include "core/version.h"

namespace skyrelay {
namespace {

struct ToyConfig {
  std::string name = "toy";
  double rate_hz = 2.5;
  int count = 3;
  bool flag = false;
  std::vector<double> levels_m = {10.0, 20.0};
};

/// In ToyConfig's namespace, where argument-dependent lookup finds it.
template <class C, class Visitor>
  requires std::same_as<std::remove_const_t<C>, ToyConfig>
void for_each_field(C& c, Visitor& v) {
  v.field("name", c.name, config::kPlain);
  v.table("model");
  v.field("rate_hz", c.rate_hz, config::kKeyed);
  v.field("count", c.count, config::kPlain);
  v.field("flag", c.flag, config::kKeyed);
  v.field("levels_m", c.levels_m, config::kKeyed);
  v.end();
}

ToyConfig parse(const std::string& text) {
  ToyConfig c;
  config::parse_toml(c, text, "toy.toml");
  return c;
}

std::string error_of(const std::string& text) {
  try {
    (void)parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, ReadsOverDefaultsAndRoundTrips) {
  const ToyConfig c = parse("name = \"a\\nb\"\n[model]\nrate_hz = 4\nlevels_m = [1.5]\n");
  EXPECT_EQ(c.name, "a\nb");
  EXPECT_EQ(c.rate_hz, 4.0) << "an integer is taken as a number";
  EXPECT_EQ(c.count, 3) << "absent keys keep their defaults";
  EXPECT_EQ(c.levels_m, std::vector<double>{1.5});
  const std::string printed = config::to_toml(c, "toy");
  EXPECT_EQ(printed.rfind("# toy\n", 0), 0u);
  const ToyConfig back = parse(printed);
  EXPECT_EQ(back.name, c.name);
  EXPECT_EQ(back.rate_hz, c.rate_hz);
  EXPECT_EQ(back.levels_m, c.levels_m);
  EXPECT_EQ(config::to_toml(back, "toy"), printed);
}

TEST(Config, KeyTextHoldsOnlyKeyedFields) {
  ToyConfig c;
  EXPECT_EQ(config::key_text(c, "toy-key-v1"),
            "toy-key-v1\nmodel.rate_hz = 2.5\nmodel.flag = false\nmodel.levels_m = [10.0, 20.0]\n");
  ToyConfig other = c;
  other.count = 9;
  other.name = "x";
  EXPECT_EQ(config::key_text(other, "v"), config::key_text(c, "v")) << "plain fields leave the key alone";
  other.rate_hz = 3;
  EXPECT_NE(config::key_text(other, "v"), config::key_text(c, "v"));
}

TEST(Config, FirstDifferenceNamesTheFirstFieldThatDiffers) {
  ToyConfig a, b;
  EXPECT_FALSE(config::first_difference(a, b).has_value());
  b.count = 9;  // a plain field counts too
  b.levels_m = {1.0};
  const auto d = config::first_difference(a, b);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->key, "model.count");
  EXPECT_EQ(d->a, "3");
  EXPECT_EQ(d->b, "9");
  a.count = 9;
  const auto e = config::first_difference(a, b);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->key, "model.levels_m");
  EXPECT_EQ(e->a, "[10.0, 20.0]");
  EXPECT_EQ(e->b, "[1.0]");
  b.name = "x = y";  // a value holding " = " is split at the key's
  a.levels_m = b.levels_m;
  const auto f = config::first_difference(a, b);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->key, "name");
  EXPECT_EQ(f->b, "\"x = y\"");
}

TEST(Config, BadInputNamesFileAndKey) {
  EXPECT_EQ(error_of("[model]\nrate = 1\n"), "toy.toml: unknown key 'model.rate'");
  EXPECT_EQ(error_of("colour = 1\n"), "toy.toml: unknown key 'colour'");
  EXPECT_EQ(error_of("[model]\nrate_hz = nan\n"), "toy.toml: key 'model.rate_hz': expected a finite number, got nan");
  EXPECT_EQ(error_of("[model]\nrate_hz = inf\n"), "toy.toml: key 'model.rate_hz': expected a finite number, got inf");
  EXPECT_EQ(error_of("[model]\ncount = 1.5\n"), "toy.toml: key 'model.count': expected an integer");
  EXPECT_EQ(error_of("[model]\nflag = 1\n"), "toy.toml: key 'model.flag': expected true or false");
  EXPECT_EQ(error_of("model = 3\n"), "toy.toml: key 'model': expected a table [model]");
  EXPECT_NE(error_of("[model\n").find("toy.toml:1:"), std::string::npos) << "syntax errors give line:column";
}

TEST(Config, NumbersPrintExactlyAndAsFloats) {
  EXPECT_EQ(config::number_text(2.0), "2.0");
  EXPECT_EQ(config::number_text(0.1), "0.1");
  EXPECT_EQ(config::number_text(1e300), "1e+300");
  EXPECT_EQ(config::number_text(500000.0), "500000.0");  // not 5e+05
  EXPECT_EQ(config::number_text(-2e14), "-200000000000000.0");
  EXPECT_EQ(config::number_text(1e15), "1e+15");
  EXPECT_EQ(config::number_text(525600.5), "525600.5");
  EXPECT_EQ(config::number_text(INFINITY), "inf");
}

TEST(Provenance, CanonicalTextAndKey) {
  Provenance p("toy-format 3");
  p.add_hash("terrain", std::string(64, 'a')).add_text("config", "x = 1\n");
  // The software is the version and the start of the source hash (16 hex digits).
  ASSERT_EQ(software_id().rfind("skyrelay " + std::string(kVersion) + " source ", 0), 0u) << software_id();
  ASSERT_EQ(software_id().size(), ("skyrelay " + std::string(kVersion) + " source ").size() + 16);
  const std::string expect = "format toy-format 3\nsoftware " + software_id() + "\nterrain " +
                             std::string(64, 'a') + "\nconfig " + sha256_hex("x = 1\n") + "\n";
  EXPECT_EQ(p.text(), expect);
  EXPECT_EQ(p.key(), sha256_hex(expect));
  EXPECT_NE(p.json().find("\"key\":\"" + p.key() + "\""), std::string::npos) << p.json();
  Provenance q("toy-format 3");
  q.add_text("config", "x = 1\n").add_hash("terrain", std::string(64, 'a'));
  EXPECT_NE(q.key(), p.key()) << "the order of inputs is part of the stamp";
  Provenance r("toy-format 4");
  r.add_hash("terrain", std::string(64, 'a')).add_text("config", "x = 1\n");
  EXPECT_NE(r.key(), p.key()) << "the format version is part of the stamp";
}

}  // namespace
}  // namespace skyrelay
