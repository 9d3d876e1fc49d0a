#pragma once
// Particles from a CSV file with a header row naming at least the columns x, y, z, r (in
// metres; other columns are ignored), as particles.csv has them: what `recoat analyze` reads.
#include <istream>
#include <string>
#include <vector>

#include "recoat/scene.hpp"

namespace recoat {

// Appends each row's centre and radius. Throws InvalidScene naming `source` and the line of the
// first bad row: a missing column, a value that is not a finite number, r <= 0.
void read_particles_csv(std::istream& in, const std::string& source, std::vector<Vec3>& centres,
                        std::vector<double>& radii);

}  // namespace recoat
