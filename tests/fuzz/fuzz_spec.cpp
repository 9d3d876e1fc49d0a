// libFuzzer target: a spec's text through the strict JSON reader and each kind's parser and
// validation, as `recoat validate` and the server's admission take it. Any input may be
// refused (InvalidScene); none may crash, leak, overflow or hit undefined behaviour.
#include <cstddef>
#include <cstdint>
#include <string>

#include "recoat/spec_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const nlohmann::json doc = recoat::parse_json_document(text);
    const std::string kind = recoat::spec_kind(doc);
    if (kind == "custom") recoat::parse_custom_spec(doc);
    else if (kind == "packing") recoat::parse_packing_spec(doc);
    else recoat::parse_recoating_spec(doc);
  } catch (const recoat::InvalidScene&) {
  }
  return 0;
}
