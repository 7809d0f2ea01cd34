// A recursive-descent reader of Python literals, written here because no library on the suite's
// list reads them from C++ (mrcal's own reader is Python's ast.literal_eval) and a malformed file
// must give an error with its line and column.
#include "core/python_literal.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <utility>

#include "core/error.h"

namespace stereocal {

const PyValue* PyValue::Find(const std::string& key) const {
  for (const auto& e : entries)
    if (e.first == key) return &e.second;
  return nullptr;
}

const char* PyKindName(PyValue::Kind k) {
  switch (k) {
    case PyValue::Kind::kNone:
      return "None";
    case PyValue::Kind::kBool:
      return "a boolean";
    case PyValue::Kind::kNumber:
      return "a number";
    case PyValue::Kind::kString:
      return "a string";
    case PyValue::Kind::kBytes:
      return "a byte string";
    case PyValue::Kind::kList:
      return "a list";
    case PyValue::Kind::kDict:
      return "a dict";
  }
  return "?";
}

namespace {

// A string escape's character: Python's one-character escapes; an escaped newline continues the
// line. Other escapes (\xNN, octal, unicode) only occur in optimization_inputs, which we do not
// interpret: kept verbatim.
void AppendEscaped(char e, std::string* text) {
  static constexpr std::pair<char, char> kEscapes[] = {{'n', '\n'},  {'t', '\t'},  {'r', '\r'},
                                                       {'\\', '\\'}, {'\'', '\''}, {'"', '"'}};
  if (e == '\n') return;
  for (const auto& [code, c] : kEscapes) {
    if (e == code) {
      *text += c;
      return;
    }
  }
  *text += '\\';
  *text += e;
}

class PyLiteralParser {
 public:
  PyLiteralParser(const std::string& text, const std::string& path, const std::string& format)
      : s_(text), path_(path), format_(format) {}

  PyValue ParseDocument() {
    SkipSpace();
    if (AtEnd()) throw Error("empty file, expected a Python dict '{...}'");
    PyValue v = ParseValue(0);
    SkipSpace();
    if (!AtEnd()) throw Error("unexpected content after the closing '}'");
    return v;
  }

 private:
  static constexpr int kMaxDepth = 32;

  bool AtEnd() const { return pos_ >= s_.size(); }

  InputError Error(const std::string& what) const {
    int line = 1, col = 1;
    for (size_t i = 0; i < pos_ && i < s_.size(); ++i) {
      if (s_[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    return FileError(path_, "malformed " + format_ + " at line " + std::to_string(line) +
                                " column " + std::to_string(col) + ": " + what);
  }
  InputError Truncated(const std::string& expected) const {
    return FileError(path_, "truncated " + format_ + ": the file ends while " + expected);
  }

  int Line() const {
    int line = 1;
    for (size_t i = 0; i < pos_ && i < s_.size(); ++i) line += s_[i] == '\n';
    return line;
  }

  void SkipSpace() {
    while (!AtEnd()) {
      const char c = s_[pos_];
      if (c == '#') {
        while (!AtEnd() && s_[pos_] != '\n') ++pos_;
      } else if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v') {
        ++pos_;
      } else if (c == '\\' && pos_ + 1 < s_.size() && s_[pos_ + 1] == '\n') {
        pos_ += 2;  // explicit line continuation
      } else {
        break;
      }
    }
  }

  std::string Found() const {
    if (AtEnd()) return "end of file";
    const char c = s_[pos_];
    if (c >= 32 && c < 127) return std::string("'") + c + "'";
    char buf[16];
    std::snprintf(buf, sizeof(buf), "byte 0x%02x", static_cast<unsigned char>(c));
    return buf;
  }

  PyValue ParseValue(int depth) {
    if (depth > kMaxDepth) throw Error("nesting too deep");
    SkipSpace();
    if (AtEnd()) throw Truncated("expecting a value");
    const char c = s_[pos_];
    if (c == '{') return ParseDict(depth);
    if (c == '[') return ParseList(depth, ']');
    if (c == '(') return ParseList(depth, ')');
    if (c == '\'' || c == '"') return ParseString();
    if ((c == 'b' || c == 'B' || c == 'r' || c == 'R') && pos_ + 1 < s_.size() &&
        (s_[pos_ + 1] == '\'' || s_[pos_ + 1] == '"' ||
         ((s_[pos_ + 1] == 'b' || s_[pos_ + 1] == 'B' || s_[pos_ + 1] == 'r' ||
           s_[pos_ + 1] == 'R') &&
          pos_ + 2 < s_.size() && (s_[pos_ + 2] == '\'' || s_[pos_ + 2] == '"')))) {
      return ParseString();
    }
    if (c == '-' || c == '+' || c == '.' || (c >= '0' && c <= '9')) return ParseNumber();
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') return ParseName();
    throw Error("expected a value, found " + Found());
  }

  PyValue ParseDict(int depth) {
    PyValue v;
    v.kind = PyValue::Kind::kDict;
    v.line = Line();
    ++pos_;  // '{'
    while (true) {
      SkipSpace();
      if (AtEnd()) throw Truncated("reading a dict (no closing '}')");
      if (s_[pos_] == '}') {
        ++pos_;
        return v;
      }
      const PyValue key = ParseValue(depth + 1);
      if (key.kind != PyValue::Kind::kString) {
        throw Error(std::string("dict keys must be strings, found ") + PyKindName(key.kind));
      }
      SkipSpace();
      if (AtEnd()) throw Truncated("reading the value of key '" + key.text + "'");
      if (s_[pos_] != ':')
        throw Error("expected ':' after key '" + key.text + "', found " + Found());
      ++pos_;
      PyValue value = ParseValue(depth + 1);
      if (v.Find(key.text)) throw Error("duplicate key '" + key.text + "'");
      v.entries.emplace_back(key.text, std::move(value));
      SkipSpace();
      if (AtEnd()) throw Truncated("reading a dict (no closing '}')");
      if (s_[pos_] == ',') {
        ++pos_;
      } else if (s_[pos_] != '}') {
        throw Error("expected ',' or '}' after the value of '" + key.text + "', found " + Found());
      }
    }
  }

  PyValue ParseList(int depth, char close) {
    PyValue v;
    v.kind = PyValue::Kind::kList;
    v.line = Line();
    ++pos_;
    const std::string what = std::string("reading a list (no closing '") + close + "')";
    while (true) {
      SkipSpace();
      if (AtEnd()) throw Truncated(what);
      if (s_[pos_] == close) {
        ++pos_;
        return v;
      }
      v.items.push_back(ParseValue(depth + 1));
      SkipSpace();
      if (AtEnd()) throw Truncated(what);
      if (s_[pos_] == ',') {
        ++pos_;
      } else if (s_[pos_] != close) {
        throw Error(std::string("expected ',' or '") + close + "' in a list, found " + Found());
      }
    }
  }

  // One or more adjacent string literals (Python concatenates them).
  PyValue ParseString() {
    PyValue v;
    v.kind = PyValue::Kind::kString;
    v.line = Line();
    bool first = true;
    while (true) {
      SkipSpace();
      if (AtEnd()) break;
      size_t p = pos_;
      bool is_bytes = false, raw = false;
      auto is_prefix = [](char c) { return c == 'b' || c == 'B' || c == 'r' || c == 'R'; };
      while (p < s_.size() && is_prefix(s_[p]) && p - pos_ < 2) {
        if (s_[p] == 'b' || s_[p] == 'B') is_bytes = true;
        if (s_[p] == 'r' || s_[p] == 'R') raw = true;
        ++p;
      }
      if (p >= s_.size() || (s_[p] != '\'' && s_[p] != '"')) break;
      if (!first && is_bytes != (v.kind == PyValue::Kind::kBytes)) {
        throw Error("cannot concatenate a string and a byte string");
      }
      if (is_bytes) v.kind = PyValue::Kind::kBytes;
      first = false;
      pos_ = p;
      const char quote = s_[pos_++];
      while (true) {
        if (AtEnd()) throw Truncated("reading a string (no closing quote)");
        const char c = s_[pos_++];
        if (c == quote) break;
        if (c == '\n') throw Error("newline inside a string");
        if (c == '\\' && !raw) {
          if (AtEnd()) throw Truncated("reading a string (no closing quote)");
          AppendEscaped(s_[pos_++], &v.text);
        } else {
          v.text += c;
        }
      }
    }
    return v;
  }

  PyValue ParseNumber() {
    PyValue v;
    v.kind = PyValue::Kind::kNumber;
    v.line = Line();
    const size_t start = pos_;
    if (s_[pos_] == '+' || s_[pos_] == '-') {
      ++pos_;
      SkipSpace();
      if (AtEnd()) throw Truncated("reading a number");
      if (std::isalpha(static_cast<unsigned char>(s_[pos_]))) {
        // -inf / -nan
        PyValue name = ParseName();
        if (name.kind != PyValue::Kind::kNumber) throw Error("expected a number after the sign");
        if (s_[start] == '-') name.number = -name.number;
        return name;
      }
    }
    std::string token;
    for (size_t i = start; i < pos_; ++i)
      if (s_[i] == '-' || s_[i] == '+') token += s_[i];
    bool has_digit = false, is_float = false;
    while (!AtEnd()) {
      const char c = s_[pos_];
      if (c >= '0' && c <= '9') {
        has_digit = true;
      } else if (c == '.') {
        is_float = true;
      } else if (c == 'e' || c == 'E') {
        is_float = true;
        token += c;
        ++pos_;
        if (!AtEnd() && (s_[pos_] == '+' || s_[pos_] == '-')) token += s_[pos_++];
        continue;
      } else if (c == '_') {
        ++pos_;  // Python digit separator
        continue;
      } else {
        break;
      }
      token += c;
      ++pos_;
    }
    if (!has_digit) throw Error("malformed number '" + token + "'");
    if (!AtEnd() && (std::isalpha(static_cast<unsigned char>(s_[pos_])))) {
      throw Error("malformed number '" + token + s_[pos_] + "...'");
    }
    char* end = nullptr;
    errno = 0;
    v.number = std::strtod(token.c_str(), &end);
    if (end != token.c_str() + token.size()) throw Error("malformed number '" + token + "'");
    v.is_integer = !is_float;
    v.text = token;
    return v;
  }

  PyValue ParseName() {
    PyValue v;
    v.line = Line();
    const size_t start = pos_;
    while (!AtEnd() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_'))
      ++pos_;
    const std::string name = s_.substr(start, pos_ - start);
    if (name == "None") {
      v.kind = PyValue::Kind::kNone;
    } else if (name == "True" || name == "False") {
      v.kind = PyValue::Kind::kBool;
      v.number = name == "True";
    } else if (name == "nan" || name == "NaN" || name == "inf" || name == "Infinity" ||
               name == "inf" || name == "Inf") {
      // Not Python literals, but numpy's repr writes them; accept to report "non-finite".
      v.kind = PyValue::Kind::kNumber;
      v.number = (name[0] == 'n' || name[0] == 'N') ? NAN : INFINITY;
      v.text = name;
    } else {
      pos_ = start;
      throw Error("unexpected name '" + name + "' (not a Python literal)");
    }
    return v;
  }

  const std::string& s_;
  const std::string& path_;
  const std::string& format_;
  size_t pos_ = 0;
};

}  // namespace

PyValue ParsePythonLiteral(const std::string& text, const std::string& path,
                           const std::string& format) {
  return PyLiteralParser(text, path, format).ParseDocument();
}

}  // namespace stereocal
