#pragma once
// SHA-256 (OpenSSL) as lowercase hex: the checksums of the job service's file manifests, which
// the server computes once and the client verifies after a download.
#include <filesystem>
#include <string>

namespace recoat {

std::string sha256_hex(const std::string& bytes);
std::string sha256_file_hex(const std::filesystem::path& file);  // throws std::runtime_error

}  // namespace recoat
