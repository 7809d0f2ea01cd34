// core/python_literal.h on hand-made texts: every kind of value, and each error with its place.
#include "core/python_literal.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "core/error.h"
#include "tests/test_util.h"

using namespace stereocal;

namespace {

PyValue Parse(const std::string& text) { return ParsePythonLiteral(text, "in.txt", ".literal"); }

std::string ErrorOf(const std::string& text) {
  return test::InputErrorOf([&] { Parse(text); });
}

}  // namespace

TEST_CASE("python literal: a dict of every kind of value", "[unit][python_literal]") {
  const PyValue v = Parse(
      "# comment line\n"
      "{\n"
      "  'none': None, 'yes': True, 'no': False,\n"
      "  \"int\": -12, 'float': 2.5e-3, 'sep': 1_000,\n"
      "  'list': [1, 2.0, ], 'tuple': (3, 4),\n"
      "  'joined': 'ab' \"cd\", 'bytes': b'\\x00z',\n"
      "  'esc': 'a\\tb\\\\c', 'raw': r'a\\n',\n"
      "  'inf': -inf, 'nan': nan,\n"
      "}\n");
  REQUIRE(v.kind == PyValue::Kind::kDict);
  CHECK(v.entries.size() == 14);
  CHECK(v.Find("none")->kind == PyValue::Kind::kNone);
  CHECK(v.Find("yes")->kind == PyValue::Kind::kBool);
  CHECK(v.Find("yes")->number == 1);
  CHECK(v.Find("no")->number == 0);
  CHECK(v.Find("int")->number == -12);
  CHECK(v.Find("int")->is_integer);
  CHECK(v.Find("float")->number == 2.5e-3);
  CHECK_FALSE(v.Find("float")->is_integer);
  CHECK(v.Find("sep")->number == 1000);
  const PyValue& list = *v.Find("list");
  REQUIRE(list.kind == PyValue::Kind::kList);
  REQUIRE(list.items.size() == 2);
  CHECK(list.items[1].number == 2.0);
  CHECK(v.Find("tuple")->kind == PyValue::Kind::kList);
  CHECK(v.Find("tuple")->items[1].number == 4);
  CHECK(v.Find("joined")->text == "abcd");
  CHECK(v.Find("bytes")->kind == PyValue::Kind::kBytes);
  CHECK(v.Find("bytes")->text == "\\x00z");  // kept verbatim: not interpreted
  CHECK(v.Find("esc")->text == "a\tb\\c");
  CHECK(v.Find("raw")->text == "a\\n");
  CHECK(v.Find("inf")->number == -INFINITY);
  CHECK(std::isnan(v.Find("nan")->number));
  CHECK(v.Find("missing") == nullptr);
  // Lines where each value starts (the dict on line 2, 'list' on line 5).
  CHECK(v.line == 2);
  CHECK(list.line == 5);
}

TEST_CASE("python literal: errors name the file, the place and the problem",
          "[unit][python_literal]") {
  CHECK_THAT(ErrorOf(""), Catch::Contains("in.txt: malformed .literal at line 1 column 1: "
                                          "empty file"));
  CHECK_THAT(ErrorOf("{'a': [1, 2"),
             Catch::Contains("in.txt: truncated .literal: the file ends while reading a list "
                             "(no closing ']')"));
  CHECK_THAT(ErrorOf("{'a': 1,\n 'b' 2}"),
             Catch::Contains("at line 2 column 6: expected ':' after key 'b', found '2'"));
  CHECK_THAT(ErrorOf("{'a': 1, 'a': 2}"), Catch::Contains("duplicate key 'a'"));
  CHECK_THAT(ErrorOf("{1: 2}"), Catch::Contains("dict keys must be strings, found a number"));
  CHECK_THAT(ErrorOf("{'a': array([1])}"),
             Catch::Contains("unexpected name 'array' (not a Python literal)"));
  CHECK_THAT(ErrorOf("{'a': 'x' b'y'}"),
             Catch::Contains("cannot concatenate a string and a byte string"));
  CHECK_THAT(ErrorOf("{'a': 'x\ny'}"), Catch::Contains("newline inside a string"));
  CHECK_THAT(ErrorOf("{'a': 1} 2"), Catch::Contains("unexpected content after the closing '}'"));
  CHECK_THAT(ErrorOf("{'a': 1e}"), Catch::Contains("malformed number '1e'"));
  CHECK_THAT(ErrorOf("{'a': 12abc}"), Catch::Contains("malformed number '12a...'"));
  CHECK_THAT(ErrorOf("{'a' : 1 ; }"),
             Catch::Contains("expected ',' or '}' after the value of 'a', found ';'"));
  CHECK_THAT(ErrorOf(std::string(40, '[')), Catch::Contains("nesting too deep"));
  CHECK_THAT(ErrorOf("{'a': \x01}"), Catch::Contains("expected a value, found byte 0x01"));
}
