#include "recoat/run_errors.hpp"

namespace recoat {

std::string describe_field_errors(const std::vector<FieldError>& errors) {
  constexpr std::size_t kMaxDescribed = 5;
  std::string s;
  for (std::size_t i = 0; i < errors.size() && i < kMaxDescribed; ++i)
    s += (s.empty() ? "" : "; ") + errors[i].field + " = " + errors[i].value + " (allowed: " + errors[i].allowed + ")";
  if (errors.size() > kMaxDescribed) s += "; and " + std::to_string(errors.size() - kMaxDescribed) + " more";
  return s;
}

std::string describe_run_failure(std::exception_ptr error) {
  try {
    std::rethrow_exception(error);
  } catch (const UnstableRun& e) {
    return std::string("unstable run: ") + e.what();
  } catch (const InvalidScene& e) {
    return "invalid spec: " + describe_field_errors(e.errors());
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "an unknown error";
  }
}

}  // namespace recoat
