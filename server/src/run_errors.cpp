#include "run_errors.hpp"

#include <cerrno>
#include <cstdio>

namespace recoat::server {

std::string short_number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

std::string describe_run_failure(std::exception_ptr error, const std::filesystem::path& data_dir) {
  const bool no_space_errno = errno == ENOSPC;
  std::string why = recoat::describe_run_failure(error);
  try {
    std::rethrow_exception(error);
  } catch (const UnstableRun&) {
    return why;  // the physics, not the disk
  } catch (const InvalidScene&) {
    return why;
  } catch (...) {
  }
  std::error_code ec;
  const auto space = std::filesystem::space(data_dir, ec);
  if (no_space_errno || (!ec && space.available < (1u << 20)))
    why = "no space left in the data folder (" + std::to_string(ec ? 0 : space.available) + " bytes free): " + why;
  return why;
}

}  // namespace recoat::server
