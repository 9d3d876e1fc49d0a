#pragma once
// Files that are either whole or absent: written to a temporary name beside the target, then
// renamed over it, so a crash or a full disk never leaves half a file under the real name.
#include <filesystem>
#include <string_view>

namespace recoat {

// A temporary name beside `path`, unique within this process and among processes.
std::filesystem::path temporary_beside(const std::filesystem::path& path);

// Writes `content` to `path` atomically; throws std::runtime_error naming the file when it cannot
// (the temporary file is removed).
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace recoat
