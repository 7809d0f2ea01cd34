// YamlNode (core/yaml_reader.h): every message names the file, the line and the dotted key.
#include "core/yaml_reader.h"

#include <catch2/catch.hpp>
#include <functional>
#include <string>

#include "core/error.h"
#include "tests/test_util.h"

using namespace stereocal;
using stereocal::test::InputErrorMessage;

namespace {}  // namespace

TEST_CASE("YamlNode: unknown and duplicate keys name the line of the key", "[unit][core][yaml]") {
  const YamlNode root = ParseYaml("a: 1\nb:\n  c: 2\n  d: 3\n", "f.yaml");
  CHECK(InputErrorMessage([&] { root["b"].ExpectMap({"c"}); }) ==
        "f.yaml:4: b.d: unknown key (allowed here: c)");
  const YamlNode dup = ParseYaml("a: 1\nx: 2\na: 3\n", "d.yaml");
  CHECK(InputErrorMessage([&] { dup.ExpectMap({"a", "x"}); }) == "d.yaml:3: a: duplicate key");
  CHECK(InputErrorMessage([&] { root.ExpectMap({"a", "b"}); }).empty());
}

TEST_CASE("YamlNode: missing keys report their map's line; required keys say what is missing",
          "[unit][core][yaml]") {
  const YamlNode root = ParseYaml("top: 1\nm:\n  x: 1\n", "f.yaml");
  CHECK(InputErrorMessage([&] { root["m"]["y"].Double(); }) == "f.yaml:3: m.y: missing");
  CHECK(InputErrorMessage([&] { root["m"].Required("y", "a number"); }) ==
        "f.yaml:3: m.y: missing (a number)");
  CHECK(InputErrorMessage([&] { root["none"]["deeper"].Int(); }).find("none.deeper: missing") !=
        std::string::npos);
  CHECK(!root["none"].Has("deeper"));
  CHECK(root["m"].Required("x").Int() == 1);
}

TEST_CASE("YamlNode: typed values and lists with their shape", "[unit][core][yaml]") {
  const YamlNode root = ParseYaml(
      "size: [640, 480]\nbad: [1, x]\nwide: 3000000000\nt: [1, 2]\nname: {a: 1}\nflag: yes\n",
      "v.yaml");
  CHECK(root["size"].Ints(2, "[width, height]") == std::vector<int>{640, 480});
  CHECK(InputErrorMessage([&] { root["bad"].Ints(2); }) ==
        "v.yaml:2: bad[1]: expected an integer, got 'x'");
  CHECK(InputErrorMessage([&] { root["wide"].Ints(); }).find("expected a list") !=
        std::string::npos);
  CHECK(InputErrorMessage([&] { root["t"].Vec3("[x, y, z] in metres"); }) ==
        "v.yaml:4: t: expected [x, y, z] in metres (3 numbers), got 2");
  CHECK(InputErrorMessage([&] { root["name"].String(); }) == "v.yaml:5: name: expected a string");
  CHECK(root["flag"].Bool());
  CHECK(root["wide"].Int() == 3000000000LL);
}

TEST_CASE("YamlNode: free-key maps in file order; quoted key style; parse errors",
          "[unit][core][yaml]") {
  const YamlNode root =
      ParseYaml("topics: {cam1: /r, cam0: /l}\nn: -1\n", "s.yaml", YamlKeyStyle::kQuoted);
  const auto entries = root["topics"].Entries();
  REQUIRE(entries.size() == 2);
  CHECK(entries[0].first == "cam1");
  CHECK(entries[0].second.String() == "/r");
  CHECK(InputErrorMessage([&] { root["n"].Fail("must be >= 0"); }) ==
        "s.yaml:2: key 'n': must be >= 0");
  CHECK(InputErrorMessage([&] { root.Fail("expected a YAML map"); }) ==
        "s.yaml:1: expected a YAML map");
  CHECK(InputErrorMessage([] {
          ParseYaml("a: [1, 2\n", "p.yaml");
        }).find("p.yaml:2: not valid YAML") == 0);
  CHECK(InputErrorMessage([] { LoadYamlFile("/nonexistent/x.yaml"); }) ==
        "/nonexistent/x.yaml: no such file");
}
