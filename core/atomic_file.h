// Writing a file so that a reader never sees it half-written: the bytes go to a temporary
// sibling (same folder, so the rename cannot cross file systems), which is then renamed over the
// target. Used for every file the suite writes (CALDIR, session, eval outputs); the one home of
// the temporary-sibling-and-rename step.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace stereocal {

// A path without a trailing separator, so parent_path()/filename() mean what they say.
std::filesystem::path NormalizedPath(const std::string& path);

// A hidden, not yet used name next to `target` (".NAME.tmp-PID-N").
std::string TempSiblingPath(const std::filesystem::path& target);

// Writes `bytes` to a temporary sibling of `path`, then renames it over `path`; creates the
// parent folder. Overwrites an existing file. FileError naming `path` on any failure (the
// temporary file is removed).
void WriteFileAtomic(const std::string& path, const std::string& bytes);

// Throws OverwriteRefused(path) (core/error.h) when `path` exists and !force, FileError when it
// is a folder.
void CheckOverwrite(const std::string& path, bool force);

// WriteFileAtomic for a file the user may have written: refuses an existing `path` unless
// `force` (CheckOverwrite).
void WriteTextFileAtomic(const std::string& path, const std::string& text, bool force);

// The same for writers that need a file name (e.g. an image encoder or core's WritePfm): `write`
// writes the temporary path and throws on failure.
void WriteFileAtomicWith(const std::string& path,
                         const std::function<void(const std::string& tmp_path)>& write);

}  // namespace stereocal
