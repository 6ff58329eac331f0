// Small file helpers shared by every writer of the project.
#pragma once

#include <string>

namespace ijpf::filter {

// Writes `contents` to a temporary file in the directory of `path`, flushes it, then renames it
// over `path`, so that a reader sees the old file or the new one, never half of one. Throws
// std::runtime_error naming the path on failure (and removes the temporary file).
void write_file_atomically(const std::string& path, const std::string& contents);

// A message for one line: newlines, tabs and other control characters that came in with the
// text it quotes (a key, a value, a parser's error) written as escapes (\n, \x01).
std::string one_line(const std::string& message);

}  // namespace ijpf::filter
