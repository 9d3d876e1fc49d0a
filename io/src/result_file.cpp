#include "recoat/result_file.hpp"

#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <variant>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "recoat/atomic_file.hpp"

namespace recoat {
namespace {

namespace fs = std::filesystem;

void check(herr_t status, const char* what) {
  if (status < 0) throw std::runtime_error(std::string("HDF5: ") + what + " failed");
}
hid_t checked(hid_t id, const char* what) {
  if (id < 0) throw std::runtime_error(std::string("HDF5: ") + what + " failed");
  return id;
}

void string_attribute(hid_t obj, const char* name, const std::string& value) {
  // Fixed-length ASCII of exactly the string's size (paraview.md, VTKHDF notes).
  const hid_t type = checked(H5Tcopy(H5T_C_S1), "H5Tcopy");
  check(H5Tset_size(type, std::max<std::size_t>(1, value.size())), "H5Tset_size");
  check(H5Tset_cset(type, H5T_CSET_ASCII), "H5Tset_cset");
  const hid_t space = checked(H5Screate(H5S_SCALAR), "H5Screate");
  const hid_t attr = checked(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), "H5Acreate2");
  check(H5Awrite(attr, type, value.empty() ? " " : value.c_str()), "H5Awrite");
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
}

void double_attribute(hid_t obj, const char* name, double value) {
  const hid_t space = checked(H5Screate(H5S_SCALAR), "H5Screate");
  const hid_t attr = checked(H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT), "H5Acreate2");
  check(H5Awrite(attr, H5T_NATIVE_DOUBLE, &value), "H5Awrite");
  H5Aclose(attr);
  H5Sclose(space);
}

// A chunked, deflate-compressed dataset of the given shape, with a units attribute.
void dataset(hid_t group, const char* name, hid_t type, const void* data, const std::vector<hsize_t>& dims,
             const char* units) {
  const hid_t space = checked(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "H5Screate_simple");
  const hid_t dcpl = checked(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate");
  hsize_t count = 1;
  for (hsize_t d : dims) count *= d;
  if (count > 0) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = std::min<hsize_t>(dims[0], 16384);
    check(H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()), "H5Pset_chunk");
    check(H5Pset_shuffle(dcpl), "H5Pset_shuffle");
    check(H5Pset_deflate(dcpl, 4), "H5Pset_deflate");
  }
  const hid_t set = checked(H5Dcreate2(group, name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), "H5Dcreate2");
  if (count > 0) check(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "H5Dwrite");
  if (*units) string_attribute(set, "units", units);
  H5Dclose(set);
  H5Pclose(dcpl);
  H5Sclose(space);
}

void write_particles(hid_t parent, const char* name, const ParticleSnapshot& p, double time) {
  const hid_t g = checked(H5Gcreate2(parent, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "H5Gcreate2");
  double_attribute(g, "time", time);
  const hsize_t n = p.size();
  std::vector<double> x(3 * n), v(3 * n), w(3 * n);
  std::vector<std::int64_t> id(n), conn(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      x[3 * i + a] = p.position[i][a];
      v[3 * i + a] = p.velocity[i][a];
      w[3 * i + a] = p.angular_velocity[i][a];
    }
    id[i] = static_cast<std::int64_t>(p.id[i]);
    conn[i] = static_cast<std::int64_t>(i);  // Polyvertex topology needs it (paraview.md)
  }
  dataset(g, "position", H5T_NATIVE_DOUBLE, x.data(), {n, 3}, "m");
  dataset(g, "velocity", H5T_NATIVE_DOUBLE, v.data(), {n, 3}, "m/s");
  dataset(g, "angular_velocity", H5T_NATIVE_DOUBLE, w.data(), {n, 3}, "rad/s");
  dataset(g, "radius", H5T_NATIVE_DOUBLE, p.radius.data(), {n}, "m");
  dataset(g, "id", H5T_NATIVE_INT64, id.data(), {n}, "");
  dataset(g, "connectivity", H5T_NATIVE_INT64, conn.data(), {n}, "");
  H5Gclose(g);
}

void write_field(hid_t parent, const char* name, const Field2D& f, const char* units, const char* meaning) {
  const hid_t g = checked(H5Gcreate2(parent, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "H5Gcreate2");
  dataset(g, "value", H5T_NATIVE_DOUBLE, f.value.data(), {1, hsize_t(f.ny), hsize_t(f.nx)}, units);
  double_attribute(g, "origin_x", f.x0);
  double_attribute(g, "origin_y", f.y0);
  double_attribute(g, "cell_x", f.dx);
  double_attribute(g, "cell_y", f.dy);
  double_attribute(g, "mean", f.mean());
  double_attribute(g, "std", f.stddev());
  string_attribute(g, "description", meaning);
  string_attribute(g, "layout", "(1, ny, nx), x fastest; cell (i, j) spans origin + (i, j) * cell");
  H5Gclose(g);
}

// The walls where they stood, as hexahedra ParaView can draw: a box clipped to the domain (the
// recoating boxes span three periodic widths), a plane as a flat hexahedron over the domain's
// footprint on it. Beside the cells, each wall's own shape: box corners or plane point and
// normal (NaN where the wall is of the other kind), its interaction class, its name.
void write_walls(hid_t parent, const char* name, const std::vector<Wall>& walls, const Domain& d, double time) {
  const hid_t g = checked(H5Gcreate2(parent, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "H5Gcreate2");
  double_attribute(g, "time", time);
  const hsize_t m = walls.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> points, box_lo(3 * m, nan), box_hi(3 * m, nan), plane_point(3 * m, nan), plane_normal(3 * m, nan);
  std::vector<std::int64_t> connectivity, wall_id, interaction;
  std::string names;
  auto corner = [&](const Vec3& c) { points.insert(points.end(), {c.x(), c.y(), c.z()}); };
  for (std::size_t k = 0; k < walls.size(); ++k) {
    const Wall& w = walls[k];
    Vec3 c[4];  // the cell's bottom face; its top is the bottom moved by `up`
    Vec3 up = Vec3::Zero();
    if (const Box* b = std::get_if<Box>(&w.shape)) {
      const Vec3 lo = b->lo.cwiseMax(d.lo), hi = b->hi.cwiseMin(d.hi).cwiseMax(lo);
      c[0] = lo, c[1] = Vec3(hi.x(), lo.y(), lo.z()), c[2] = Vec3(hi.x(), hi.y(), lo.z()), c[3] = Vec3(lo.x(), hi.y(), lo.z());
      up = Vec3(0, 0, hi.z() - lo.z());
      for (int a = 0; a < 3; ++a) box_lo[3 * k + a] = b->lo[a], box_hi[3 * k + a] = b->hi[a];
    } else {
      const Plane& p = std::get<Plane>(w.shape);
      const Vec3 n = p.normal.normalized();
      const Vec3 u = n.cross(std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).normalized(), v = n.cross(u);
      double u0 = INFINITY, u1 = -INFINITY, v0 = INFINITY, v1 = -INFINITY;
      for (int i = 0; i < 8; ++i) {
        const Vec3 q(i & 1 ? d.hi.x() : d.lo.x(), i & 2 ? d.hi.y() : d.lo.y(), i & 4 ? d.hi.z() : d.lo.z());
        u0 = std::min(u0, (q - p.point).dot(u)), u1 = std::max(u1, (q - p.point).dot(u));
        v0 = std::min(v0, (q - p.point).dot(v)), v1 = std::max(v1, (q - p.point).dot(v));
      }
      c[0] = p.point + u0 * u + v0 * v, c[1] = p.point + u1 * u + v0 * v;
      c[2] = p.point + u1 * u + v1 * v, c[3] = p.point + u0 * u + v1 * v;
      for (int a = 0; a < 3; ++a) plane_point[3 * k + a] = p.point[a], plane_normal[3 * k + a] = n[a];
    }
    for (const Vec3& q : c) corner(q);
    for (const Vec3& q : c) corner(q + up);
    for (int i = 0; i < 8; ++i) connectivity.push_back(static_cast<std::int64_t>(8 * k + i));
    wall_id.push_back(static_cast<std::int64_t>(k));
    interaction.push_back(w.interaction);
    names += (k ? "," : "") + w.name;
  }
  dataset(g, "points", H5T_NATIVE_DOUBLE, points.data(), {8 * m, 3}, "m");
  dataset(g, "connectivity", H5T_NATIVE_INT64, connectivity.data(), {m, 8}, "");
  dataset(g, "wall_id", H5T_NATIVE_INT64, wall_id.data(), {m}, "");
  dataset(g, "interaction_class", H5T_NATIVE_INT64, interaction.data(), {m}, "");
  dataset(g, "box_lo", H5T_NATIVE_DOUBLE, box_lo.data(), {m, 3}, "m");
  dataset(g, "box_hi", H5T_NATIVE_DOUBLE, box_hi.data(), {m, 3}, "m");
  dataset(g, "plane_point", H5T_NATIVE_DOUBLE, plane_point.data(), {m, 3}, "m");
  dataset(g, "plane_normal", H5T_NATIVE_DOUBLE, plane_normal.data(), {m, 3}, "");
  string_attribute(g, "names", names);
  string_attribute(g, "layout", "cell k (wall_id k, names[k] of the comma-separated names) = points[8k..8k+7], "
                                "a VTK hexahedron clipped to the domain; box_lo/box_hi or plane_point/plane_normal "
                                "the wall's own shape (NaN for the other kind)");
  H5Gclose(g);
}

std::string step_name(std::size_t k) {
  char b[32];
  std::snprintf(b, sizeof b, "step_%04zu", k);
  return b;
}


std::string particles_xmf(const std::vector<std::pair<double, std::size_t>>& steps, const std::string& h5 = "result.h5") {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
       "  <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const std::string at = h5 + ":/particles/" + step_name(k) + "/";
    const std::size_t n = steps[k].second;
    auto item = [&](const char* name, const char* dims, bool integer) {
      return "<DataItem Dimensions=\"" + std::string(dims) + "\" NumberType=\"" + (integer ? "Int" : "Float") +
             "\" Precision=\"8\" Format=\"HDF\">" + at + name + "</DataItem>";
    };
    const std::string N = std::to_string(n), N3 = N + " 3";
    x.precision(10);
    x << "   <Grid Name=\"" << step_name(k) << "\" GridType=\"Uniform\">\n    <Time Value=\"" << steps[k].first << "\"/>\n"
      << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << N << "\" NodesPerElement=\"1\">"
      << item("connectivity", N.c_str(), true) << "</Topology>\n"
      << "    <Geometry GeometryType=\"XYZ\">" << item("position", N3.c_str(), false) << "</Geometry>\n"
      << "    <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">" << item("radius", N.c_str(), false) << "</Attribute>\n"
      << "    <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">" << item("velocity", N3.c_str(), false) << "</Attribute>\n"
      << "    <Attribute Name=\"angular_velocity\" AttributeType=\"Vector\" Center=\"Node\">" << item("angular_velocity", N3.c_str(), false) << "</Attribute>\n"
      << "    <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">" << item("id", N.c_str(), true) << "</Attribute>\n"
      << "   </Grid>\n";
  }
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  return x.str();
}

// The walls' temporal collection: one hexahedron grid per stored step, one cell per wall.
std::string walls_xmf(const std::vector<std::pair<double, std::size_t>>& steps, const std::string& h5) {
  std::ostringstream x;
  x.precision(10);
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
       "  <Grid Name=\"walls\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const std::string at = h5 + ":/walls/" + step_name(k) + "/", M = std::to_string(steps[k].second);
    auto item = [&](const char* name, const std::string& dims, bool integer) {
      return "<DataItem Dimensions=\"" + dims + "\" NumberType=\"" + (integer ? "Int" : "Float") +
             "\" Precision=\"8\" Format=\"HDF\">" + at + name + "</DataItem>";
    };
    x << "   <Grid Name=\"" << step_name(k) << "\" GridType=\"Uniform\">\n    <Time Value=\"" << steps[k].first << "\"/>\n"
      << "    <Topology TopologyType=\"Hexahedron\" NumberOfElements=\"" << M << "\">"
      << item("connectivity", M + " 8", true) << "</Topology>\n"
      << "    <Geometry GeometryType=\"XYZ\">" << item("points", std::to_string(8 * steps[k].second) + " 3", false)
      << "</Geometry>\n"
      << "    <Attribute Name=\"wall_id\" AttributeType=\"Scalar\" Center=\"Cell\">" << item("wall_id", M, true) << "</Attribute>\n"
      << "    <Attribute Name=\"interaction_class\" AttributeType=\"Scalar\" Center=\"Cell\">"
      << item("interaction_class", M, true) << "</Attribute>\n"
      << "   </Grid>\n";
  }
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  return x.str();
}

// One cell thick in z so that all three ParaView XDMF readers load cell data (paraview.md).
std::string field_xmf(const std::vector<std::pair<std::string, std::string>>& fields, const Field2D& f, double z0, double dz) {
  std::ostringstream x;
  x.precision(10);
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n  <Grid Name=\"fields\" GridType=\"Uniform\">\n"
    << "   <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"2 " << f.ny + 1 << " " << f.nx + 1 << "\"/>\n"
    << "   <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
    << "    <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">" << z0 << " " << f.y0 << " " << f.x0 << "</DataItem>\n"
    << "    <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">" << dz << " " << f.dy << " " << f.dx << "</DataItem>\n"
    << "   </Geometry>\n";
  for (const auto& [name, path] : fields)
    x << "   <Attribute Name=\"" << name << "\" AttributeType=\"Scalar\" Center=\"Cell\"><DataItem Dimensions=\"1 " << f.ny
      << " " << f.nx << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">result.h5:" << path << "</DataItem></Attribute>\n";
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  return x.str();
}

// Writes dst through a temporary file: header attributes, then body(file), then close and
// rename; on any failure the temporary is removed and nothing appears under dst.
template <class Body>
void write_h5_atomically(const fs::path& dst, const std::string& units, const std::string& spec_json, Body&& body) {
  const fs::path tmp = temporary_beside(dst);
  const hid_t file = checked(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), "H5Fcreate");
  try {
    string_attribute(file, "units", units);
    string_attribute(file, "producer", std::string("recoat ") + RECOAT_VERSION);
    string_attribute(file, "spec", spec_json);
    body(file);
  } catch (...) {
    H5Fclose(file);
    fs::remove(tmp);
    throw;
  }
  if (H5Fclose(file) < 0) {
    fs::remove(tmp);
    throw std::runtime_error("HDF5: closing " + tmp.string() + " failed");
  }
  fs::rename(tmp, dst);
}

}  // namespace

void write_result_files(const fs::path& dir, const RecoatingResult& r, const std::string& spec_json) {
  fs::create_directories(dir);
  std::vector<std::pair<double, std::size_t>> steps, wall_steps;
  const LayerMetrics& m = r.metrics;
  write_h5_atomically(dir / "result.h5", "SI: m, s, kg, rad; packing fractions dimensionless", spec_json, [&](hid_t file) {
    const hid_t fields = checked(H5Gcreate2(file, "fields", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "H5Gcreate2");
    write_field(fields, "surface_profile", m.surface_profile, "m", "z_int: highest ray per cell, above the bed floor");
    write_field(fields, "packing_fraction", m.packing_fraction, "", "Phi_t: packing fraction per bin over t");
    write_field(fields, "packing_fraction_nominal", m.packing_fraction_nominal, "", "Phi_t0: packing fraction per bin over t0");
    H5Gclose(fields);
    write_particles(file, "final", r.final_particles, r.simulated_time);
    const hid_t parts = checked(H5Gcreate2(file, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "H5Gcreate2");
    if (r.snapshots.empty()) {
      write_particles(parts, step_name(0).c_str(), r.final_particles, r.simulated_time);
      steps.emplace_back(r.simulated_time, r.final_particles.size());
    }
    for (std::size_t k = 0; k < r.snapshots.size(); ++k) {
      write_particles(parts, step_name(k).c_str(), r.snapshots[k].particles, r.snapshots[k].time);
      const hid_t g = checked(H5Gopen2(parts, step_name(k).c_str(), H5P_DEFAULT), "H5Gopen2");
      string_attribute(g, "stage", r.snapshots[k].stage);
      H5Gclose(g);
      steps.emplace_back(r.snapshots[k].time, r.snapshots[k].particles.size());
    }
    H5Gclose(parts);
    const hid_t walls = checked(H5Gcreate2(file, "walls", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "H5Gcreate2");
    if (r.snapshots.empty()) {
      write_walls(walls, step_name(0).c_str(), r.final_walls, r.domain, r.simulated_time);
      wall_steps.emplace_back(r.simulated_time, r.final_walls.size());
    }
    for (std::size_t k = 0; k < r.snapshots.size(); ++k) {
      write_walls(walls, step_name(k).c_str(), r.snapshots[k].walls, r.domain, r.snapshots[k].time);
      wall_steps.emplace_back(r.snapshots[k].time, r.snapshots[k].walls.size());
    }
    H5Gclose(walls);
  });
  write_file_atomically(dir / "result-particles.xmf", particles_xmf(steps));
  write_file_atomically(dir / "result-walls.xmf", walls_xmf(wall_steps, "result.h5"));
  const double t0 = m.nominal_thickness > 0 ? m.nominal_thickness : 1.0;
  write_file_atomically(dir / "result-profile.xmf",
             field_xmf({{"surface_profile", "/fields/surface_profile/value"}}, m.surface_profile, 0.0, t0));
  write_file_atomically(dir / "result-packing.xmf",
             field_xmf({{"packing_fraction", "/fields/packing_fraction/value"},
                        {"packing_fraction_nominal", "/fields/packing_fraction_nominal/value"}},
                       m.packing_fraction, 0.0, t0));
}

void write_trajectory_files(const fs::path& dir, const CustomResult& r, const std::string& spec_json) {
  fs::create_directories(dir);
  std::vector<std::pair<double, std::size_t>> steps, wall_steps;
  write_h5_atomically(dir / "trajectory.h5", "SI: m, s, kg, rad", spec_json, [&](hid_t file) {
    const hid_t parts = checked(H5Gcreate2(file, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "H5Gcreate2");
    for (std::size_t k = 0; k < r.frames.size(); ++k) {
      write_particles(parts, step_name(k).c_str(), r.frames[k].particles, r.frames[k].time);
      steps.emplace_back(r.frames[k].time, r.frames[k].particles.size());
    }
    H5Gclose(parts);
    const hid_t walls = checked(H5Gcreate2(file, "walls", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "H5Gcreate2");
    for (std::size_t k = 0; k < r.frames.size(); ++k) {
      write_walls(walls, step_name(k).c_str(), r.frames[k].walls, r.domain, r.frames[k].time);
      wall_steps.emplace_back(r.frames[k].time, r.frames[k].walls.size());
    }
    H5Gclose(walls);
  });
  write_file_atomically(dir / "trajectory-particles.xmf", particles_xmf(steps, "trajectory.h5"));
  // A scene without walls gets no walls sidecar (an empty grid is no picture).
  if (!wall_steps.empty() && wall_steps.front().second > 0)
    write_file_atomically(dir / "trajectory-walls.xmf", walls_xmf(wall_steps, "trajectory.h5"));
}

void read_particles_h5(const fs::path& path, std::vector<Vec3>& centres, std::vector<double>& radii) {
  H5E_BEGIN_TRY {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file < 0) throw std::runtime_error("cannot open " + path.string() + " as HDF5");
    std::string group = "/final";
    if (H5Lexists(file, "final", H5P_DEFAULT) <= 0) {  // a trajectory: its last frame
      std::size_t k = 0;
      while (H5Lexists(file, "particles", H5P_DEFAULT) > 0 &&
             H5Lexists(file, ("particles/" + step_name(k)).c_str(), H5P_DEFAULT) > 0)
        ++k;
      if (k == 0) {
        H5Fclose(file);
        throw std::runtime_error(path.string() + " holds neither /final nor /particles/step_0000");
      }
      group = "/particles/" + step_name(k - 1);
    }
    auto read = [&](const std::string& name, std::vector<double>& data, hsize_t cols) {
      const hid_t set = H5Dopen2(file, (group + "/" + name).c_str(), H5P_DEFAULT);
      if (set < 0) throw std::runtime_error(path.string() + ": no dataset " + group + "/" + name);
      const hid_t space = H5Dget_space(set);
      hsize_t dims[2] = {0, 1};
      H5Sget_simple_extent_dims(space, dims, nullptr);
      data.resize(dims[0] * cols);
      if (dims[0] > 0) check(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), "H5Dread");
      H5Sclose(space);
      H5Dclose(set);
    };
    std::vector<double> x, r;
    read("position", x, 3);
    read("radius", radii, 1);
    H5Fclose(file);
    centres.clear();
    for (std::size_t i = 0; i < radii.size(); ++i) centres.emplace_back(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
  } H5E_END_TRY;
}

}  // namespace recoat
