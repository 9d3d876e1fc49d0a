// libFuzzer target: a spec's text through the strict JSON reader and each kind's parser and
// validation, as `recoat validate` and the server's admission take it. Any input may be
// refused; none may crash, leak, overflow or hit undefined behaviour, and what comes back must
// hold the reader's promises (checked below; a broken one aborts, which libFuzzer reports).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_assert.hpp"
#include "recoat/spec_json.hpp"

namespace {

// A refusal names at least one field, each by a non-empty path, and says what is allowed.
void check_refusal(const recoat::InvalidScene& e) {
  FUZZ_ASSERT(!e.errors().empty());
  for (const auto& f : e.errors()) FUZZ_ASSERT(!f.field.empty() && !f.allowed.empty());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nlohmann::json doc;
  try {
    doc = recoat::parse_json_document(text);
  } catch (const recoat::InvalidScene& e) {
    check_refusal(e);
    return 0;
  }
  // What the strict reader accepts, its own output reads back as the same document.
  FUZZ_ASSERT(recoat::parse_json_document(doc.dump()) == doc);
  try {
    const std::string kind = recoat::spec_kind(doc);
    FUZZ_ASSERT(kind == "recoating" || kind == "packing" || kind == "custom");
    if (kind == "custom") {
      const recoat::CustomSpec s = recoat::parse_custom_spec(doc);
      FUZZ_ASSERT(s.duration > 0 && std::isfinite(s.duration));
    } else if (kind == "packing") {
      const recoat::PackingSpec s = recoat::parse_packing_spec(doc);
      FUZZ_ASSERT(s.particles >= 1 && s.box_length > 0 && s.box_width > 0);
    } else {
      const recoat::RecoatingSpec s = recoat::parse_recoating_spec(doc);
      FUZZ_ASSERT(s.particles >= 1 && s.bed_length > 0 && s.blade_speed > 0 && std::isfinite(s.blade_speed));
    }
  } catch (const recoat::InvalidScene& e) {
    check_refusal(e);
  }
  return 0;
}
