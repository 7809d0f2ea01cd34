// Python literals (None, True/False, numbers with nan/inf as numpy writes them, strings and byte
// strings with adjacent-literal concatenation, lists, tuples, dicts with string keys, # comments):
// the text of mrcal's .cameramodel files.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace stereocal {

// One parsed literal; a tuple is a kList. `line` is where it starts (1-based).
struct PyValue {
  enum class Kind { kNone, kBool, kNumber, kString, kBytes, kList, kDict };
  Kind kind = Kind::kNone;
  double number = 0.0;
  bool is_integer = false;
  std::string text;  // string contents, or the number's token
  std::vector<PyValue> items;
  std::vector<std::pair<std::string, PyValue>> entries;
  int line = 0;

  // The value of a dict's `key`, or nullptr.
  const PyValue* Find(const std::string& key) const;
};

// "None", "a boolean", "a number", ... for messages.
const char* PyKindName(PyValue::Kind k);

// The one literal that `text` (the contents of `path`) holds. InputError naming `path`:
// "malformed FORMAT at line L column C: what" or "truncated FORMAT: the file ends while ...",
// with FORMAT e.g. ".cameramodel". Escapes other than \n \t \r \\ \' \" and a
// line continuation are kept verbatim.
PyValue ParsePythonLiteral(const std::string& text, const std::string& path,
                           const std::string& format);

}  // namespace stereocal
