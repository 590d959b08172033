// The two things every learned-state file of the project (checkpoints,
// pretrained-modules files) needs: numbers as text that reads back bit for
// bit, and a write that leaves either the old file or the whole new one.
#pragma once

#include <string>
#include <string_view>

namespace mosaic {

/// `v` in hexadecimal floating point (printf %a): strtod reads it back to the
/// same bits, infinities and NaNs included.
std::string hex_float(double v);

/// Writes all of `bytes` to descriptor `fd`, continuing short writes and
/// retrying EINTR. Returns 0 or the errno of the failure (ENOSPC when the
/// kernel took nothing without saying why).
int write_all(int fd, std::string_view bytes);

/// Writes `text` to `path` atomically and durably: a temporary file in the
/// same folder, fsync, rename over `path`, fsync of the folder. Returns "" or
/// the problem in one line naming the file (the temporary file is removed);
/// the caller throws its own error type.
std::string write_file_atomically_or_why(const std::string& path, const std::string& text);

}  // namespace mosaic
