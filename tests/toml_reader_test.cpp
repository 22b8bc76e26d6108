// The one strict TOML reader (golden/input/toml_reader.h) and the three files read through it.
#include "golden/input/toml_reader.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "golden/input/errors.h"
#include "tests/input_error.h"
#include "hwmodel/hw_config.h"
#include "tools/fps_set.h"

namespace vpsim {
namespace {

using test::input_error_of;

TEST(TomlReader, OverrideValueIsTomlOrElseAString) {
  EXPECT_EQ(parse_override(" view . width = 4 ").dotted, "view.width");
  EXPECT_EQ(parse_override("view.width=4").value().as_integer()->get(), 4);
  EXPECT_TRUE(parse_override("a=4.0").value().is_floating_point());
  EXPECT_EQ(parse_override("a=b = 3").value().as_string()->get(), "b = 3");  // "x = b = 3" is no TOML document
  EXPECT_EQ(parse_override("a=[1, 2]").value().as_array()->size(), 2u);
  auto refused = [](const std::string& text) {
    try {
      parse_override(text);
    } catch (const TomlOverrideError& e) {
      return e.key + "|" + e.what();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(refused("a"), "|override \"a\": expected key=value");
  EXPECT_EQ(refused("a..b=1"), "|override \"a..b=1\": empty key or key part before '='");
  EXPECT_EQ(refused("a.b=1e309").rfind("a.b|override \"a.b=1e309\": 1e309 is out of range for a float", 0), 0u);
}

TEST(TomlReader, SyntaxErrorsGoThroughTheTextCheckFirst) {
  try {
    parse_toml_text("a = 1\nb \xc2\xa0= 2\n", "f.toml");  // U+00A0 outside a string: toml_safe_text refuses it
    ADD_FAILURE() << "accepted";
  } catch (const TomlSyntaxError& e) {
    EXPECT_EQ(e.line, 2u);
  }
}

TEST(TomlReader, StrictTypesAndUnknownKeysFirst) {
  const toml::table root = parse_toml_text("n = 2.0\ns = 3\nb = 1\ni = 9223372036854775807\nwidht = 1\n", "f.toml");
  auto read = [&](auto body) {
    return input_error_of([&] {
      TomlReader cx("f.toml");
      TomlTable t = cx.open(&root, "");
      body(t);
      cx.throw_if_any();
    });
  };
  // An unknown key is reported before any other problem, with the nearest known key.
  EXPECT_EQ(read([](TomlTable& t) {
              for (const char* k : {"n", "s", "b", "i"}) t.find(k);
              t.integer("width", 0, 0, 10);
            }),
            "f.toml: widht: unknown key; did you mean width?");
  auto all_but = [](TomlTable& t) {
    for (const char* k : {"n", "s", "b", "i", "widht"}) t.find(k);
  };
  EXPECT_EQ(read([&](TomlTable& t) { all_but(t);
    t.integer("n", 0, 0, 10); }),
            "f.toml: n: expected an integer, got float 2");
  EXPECT_EQ(read([&](TomlTable& t) { all_but(t);
    t.string("s", ""); }), "f.toml: s: expected a string, got integer 3");
  EXPECT_EQ(read([&](TomlTable& t) { all_but(t);
    t.boolean("b", false); }),
            "f.toml: b: expected a boolean (true or false), got integer 1");
  EXPECT_EQ(read([&](TomlTable& t) { all_but(t);
    t.integer("i", 0, 0, INT32_MAX); }),
            "f.toml: i: must be an integer in 0..2147483647, got 9223372036854775807");
}

TEST(TomlReader, HardwareConfigSuggestsTheNearestKey) {
  const std::string msg = input_error_of([] { hw::parse_hw_config("[memory]\nt_lc = 3\n", "hw.toml", {}); });
  EXPECT_EQ(msg, "memory.t_lc: hw.toml: unknown key; did you mean memory.t_cl? (docs/hwmodel.md lists the keys)");
  const std::string over = input_error_of([] { hw::parse_hw_config("", "hw.toml", {"pipelinez=4"}); });
  EXPECT_NE(over.find("did you mean pipelines?"), std::string::npos) << over;
}

TEST(TomlReader, FpsSetFileThroughTheKeyTable) {
  const std::string entry = "entries = [{ name = \"a\", hw = \"vp500\" }]\n";
  auto set_error = [](const std::string& text) {
    return input_error_of([&] { parse_set(text, "s", "s.toml"); });
  };
  EXPECT_EQ(set_error("entries = [{ name = \"a\", hw = \"vp500\", hw_overide = [] }]\n"),
            "s.toml: entries[0].hw_overide: unknown key; did you mean entries[0].hw_overrides?");
  // The unknown key goes first, though a problem comes before it in the file.
  EXPECT_EQ(set_error("description = 3\n" + entry + "[[published]]\nentry = \"a\"\nfps = 1\ntag = \"S\"\nsource = \"x\"\nsorce = 1\n"),
            "s.toml: published[0].sorce: unknown key; did you mean published[0].source?");
  EXPECT_EQ(set_error("description = 3\n" + entry), "s.toml: description: expected a string, got integer 3");
  EXPECT_EQ(set_error("entries = [{ name = \"a\" }]\n"), "s.toml: entries[0].hw: missing (required)");
  EXPECT_EQ(set_error(entry + "[[published]]\nentry = \"a\"\nfps = inf\ntag = \"S\"\nsource = \"x\"\n"),
            "s.toml: published[0].fps: expected a finite number, got float inf");
  const std::string syntax = set_error("a = \xc2\xa0\n");  // toml_safe_text refuses it before toml++
  EXPECT_EQ(syntax.rfind("s.toml:1:5: ", 0), 0u) << syntax;
  EXPECT_EQ(parse_set(entry, "s", "s.toml").entries.at(0).hw, "vp500");
}

}  // namespace
}  // namespace vpsim
