#include "recoat/particles_csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "recoat/errors.hpp"

namespace recoat {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream s(line);
  std::string c;
  while (std::getline(s, c, ',')) cells.push_back(c);
  return cells;
}

// The whole cell as a finite number (strtod would take "1x" as 1 and "nan" as NaN).
bool finite_number(const std::string& cell, double& x) {
  std::size_t a = cell.find_first_not_of(" \t\r"), b = cell.find_last_not_of(" \t\r");
  if (a == std::string::npos) return false;
  const char* first = cell.data() + a;
  const char* last = cell.data() + b + 1;
  if (*first == '+') ++first;
  const auto r = std::from_chars(first, last, x);
  return r.ec == std::errc() && r.ptr == last && std::isfinite(x);
}

}  // namespace

void read_particles_csv(std::istream& in, const std::string& source, std::vector<Vec3>& centres,
                        std::vector<double>& radii) {
  std::string header;
  std::getline(in, header);
  if (!header.empty() && header.back() == '\r') header.pop_back();
  const std::vector<std::string> cols = split(header);
  auto col = [&](const char* name) {
    const auto it = std::find(cols.begin(), cols.end(), name);
    if (it == cols.end())
      throw InvalidScene({{source + " header", header.substr(0, 200), std::string("columns including x,y,z,r; missing ") + name}});
    return static_cast<std::size_t>(it - cols.begin());
  };
  const std::size_t cx = col("x"), cy = col("y"), cz = col("z"), cr = col("r");
  const std::size_t needed = std::max({cx, cy, cz, cr}) + 1;
  std::string line;
  for (std::size_t n = 2; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> cells = split(line);
    double x = 0, y = 0, z = 0, r = 0;
    if (cells.size() < needed || !finite_number(cells[cx], x) || !finite_number(cells[cy], y) ||
        !finite_number(cells[cz], z) || !finite_number(cells[cr], r) || !(r > 0))
      throw InvalidScene({{source + ":" + std::to_string(n), line.substr(0, 200), "x,y,z,r finite numbers with r > 0"}});
    centres.emplace_back(x, y, z);
    radii.push_back(r);
  }
}

}  // namespace recoat
