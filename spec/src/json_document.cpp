// A spec's text into JSON, strictly: what nlohmann's parser lets through or reports in its own
// words becomes a field error a user can act on. Duplicate keys (the parser keeps the last one
// silently, so {"kind":"recoating","kind":"packing"} would run a packing job), numbers that do
// not fit a double (1e999), and syntax errors, whose library message may quote the offending
// bytes (invalid UTF-8 that no JSON answer can carry) and is never passed on.
#include <set>
#include <string>
#include <vector>

#include "recoat/spec_json.hpp"

namespace recoat {
namespace {

using json = nlohmann::json;

struct DuplicateKey {
  std::string path, key;
};
struct TooDeep {
  std::string path;
};

// No spec nests deeper than 5; a deeper document is refused while it is read, before any
// recursive code (dump, destruction, validation) can meet it.
constexpr std::size_t kMaxDepth = 32;

// Where the parser is, as a JSON path ("walls[2].box.lo"): one frame per open object or array.
class PathTracker {
 public:
  // Returns true (keep the value); throws DuplicateKey on the second occurrence of a key.
  bool operator()(int /*depth*/, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        if (frames_.size() >= kMaxDepth) throw TooDeep{path()};
        frames_.push_back({event == json::parse_event_t::object_start, {}, {}, 0});
        break;
      case json::parse_event_t::key: {
        Frame& f = frames_.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second) throw DuplicateKey{path(), f.key};
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        frames_.pop_back();
        element_done();
        break;
      case json::parse_event_t::value:
        element_done();
        break;
    }
    return true;
  }

  // The path of the element being parsed now.
  std::string path() const {
    std::string p;
    for (const Frame& f : frames_) {
      if (f.is_object)
        p += (p.empty() ? "" : ".") + (f.key.empty() ? std::string("\"\"") : f.key);
      else
        p += "[" + std::to_string(f.index) + "]";
    }
    return p.empty() ? "(document)" : p;
  }

 private:
  struct Frame {
    bool is_object;
    std::set<std::string> keys;
    std::string key;
    std::size_t index;
  };
  void element_done() {
    if (!frames_.empty() && !frames_.back().is_object) ++frames_.back().index;
  }
  std::vector<Frame> frames_;
};

// "line L, column C" of a byte offset (1-based, as editors count).
std::string position(const std::string& text, std::size_t byte) {
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i + 1 < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

}  // namespace

json parse_json_document(const std::string& text) {
  PathTracker tracker;
  try {
    return json::parse(text, std::ref(tracker));
  } catch (const DuplicateKey& d) {
    throw InvalidScene({{d.path, "a second \"" + d.key + "\" key in one object", "each key at most once per object"}});
  } catch (const TooDeep& d) {
    throw InvalidScene({{d.path, "objects and arrays nested more than " + std::to_string(kMaxDepth) + " deep",
                         "at most " + std::to_string(kMaxDepth) + " levels"}});
  } catch (const json::parse_error& e) {
    throw InvalidScene({{"(document)", "not valid JSON at " + position(text, e.byte),
                         "a JSON document (RFC 8259, UTF-8)"}});
  } catch (const json::out_of_range&) {  // a number beyond the double range
    throw InvalidScene({{tracker.path(), "a number beyond the range of a double", "a finite number, |x| < 1.8e308"}});
  }
}

}  // namespace recoat
