#include "snapshot_h5.hpp"

#include <hdf5.h>

#include <cstdint>
#include <filesystem>

#include "mlfb/core/error.hpp"

namespace mlfb::piv::detail {

namespace {

// An owned HDF5 identifier.
struct Hid {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  Hid(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~Hid() {
    if (id >= 0) close(id);
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
};

void check(bool ok, const std::string& path, const std::string& what) {
  if (!ok) throw std::runtime_error(fmt::format("{}: cannot write {}", path, what));
}

template <class T>
void write_dataset(hid_t g, const std::string& path, const char* name, hid_t type, const std::vector<T>& v,
                   std::vector<hsize_t> dims, const char* units) {
  Hid space(H5Screate_simple(int(dims.size()), dims.data(), nullptr), H5Sclose);
  Hid dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_obj_track_times(dcpl.id, false);
  Hid ds(H5Dcreate2(g, name, type, space.id, H5P_DEFAULT, dcpl.id, H5P_DEFAULT), H5Dclose);
  check(ds.id >= 0 && H5Dwrite(ds.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0, path, name);
  if (units[0] == '\0') return;
  Hid str(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(str.id, std::char_traits<char>::length(units));
  Hid sc(H5Screate(H5S_SCALAR), H5Sclose);
  Hid a(H5Acreate2(ds.id, "units", str.id, sc.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  check(a.id >= 0 && H5Awrite(a.id, str.id, units) >= 0, path, std::string(name) + " units");
}

void write_attr(hid_t obj, const std::string& path, const char* name, const std::vector<double>& v,
                bool scalar) {
  const hsize_t n = v.size();
  Hid space(scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr), H5Sclose);
  Hid a(H5Acreate2(obj, name, H5T_IEEE_F64LE, space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  check(a.id >= 0 && H5Awrite(a.id, H5T_NATIVE_DOUBLE, v.data()) >= 0, path, name);
}

}  // namespace

std::vector<double> read_attr_array(const std::string& file, const std::string& object,
                                    const std::string& name) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  MLFB_CHECK(H5Fis_hdf5(file.c_str()) > 0, "'{}': not a readable HDF5 file", file);
  Hid f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  MLFB_CHECK(f.id >= 0, "'{}': cannot open HDF5 file", file);
  Hid o(H5Oopen(f.id, object.c_str(), H5P_DEFAULT), H5Oclose);
  MLFB_CHECK(o.id >= 0, "'{}': no object {}", file, object);
  MLFB_CHECK(H5Aexists(o.id, name.c_str()) > 0, "'{}': {} has no attribute '{}'", file, object, name);
  Hid a(H5Aopen(o.id, name.c_str(), H5P_DEFAULT), H5Aclose);
  Hid space(H5Aget_space(a.id), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.id);
  std::vector<double> v(std::size_t(std::max<hssize_t>(n, 0)));
  MLFB_CHECK(n > 0 && H5Aread(a.id, H5T_NATIVE_DOUBLE, v.data()) >= 0,
             "'{}': {} attribute '{}' is not numeric", file, object, name);
  return v;
}

void write_snapshot_file(const std::string& path, const std::vector<ParticleSnapshot>& snaps) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const std::string tmp = path + ".tmp";
  {
    Hid fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
    H5Pset_obj_track_times(fcpl.id, false);
    Hid f(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl.id, H5P_DEFAULT), H5Fclose);
    MLFB_CHECK(f.id >= 0, "'{}': cannot create HDF5 file", tmp);
    {
      const std::string schema = "mlfb.dpm.snapshot/1";
      Hid str(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(str.id, schema.size());
      Hid sc(H5Screate(H5S_SCALAR), H5Sclose);
      Hid a(H5Acreate2(f.id, "schema", str.id, sc.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
      check(a.id >= 0 && H5Awrite(a.id, str.id, schema.c_str()) >= 0, path, "schema");
    }
    Hid gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
    H5Pset_obj_track_times(gcpl.id, false);
    Hid root(H5Gcreate2(f.id, "snapshots", H5P_DEFAULT, gcpl.id, H5P_DEFAULT), H5Gclose);
    check(root.id >= 0, path, "/snapshots");
    for (const ParticleSnapshot& s : snaps) {
      Hid g(H5Gcreate2(root.id, s.step.c_str(), H5P_DEFAULT, gcpl.id, H5P_DEFAULT), H5Gclose);
      check(g.id >= 0, path, "/snapshots/" + s.step);
      const std::size_t n = s.diameter.size();
      std::vector<double> pos(3 * n), vel(3 * n);
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t k = 0; k < 3; ++k) {
          pos[3 * i + k] = s.position[i][k];
          vel[3 * i + k] = s.velocity[i][k];
        }
      write_dataset(g.id, path, "position", H5T_NATIVE_DOUBLE, pos, {n, 3}, "m");
      write_dataset(g.id, path, "velocity", H5T_NATIVE_DOUBLE, vel, {n, 3}, "m/s");
      write_dataset(g.id, path, "diameter", H5T_NATIVE_DOUBLE, s.diameter, {n}, "m");
      write_dataset(g.id, path, "species", H5T_NATIVE_INT32,
                    s.species.empty() ? std::vector<std::int32_t>(n, 0) : s.species, {n}, "");
      write_attr(g.id, path, "time", {s.time}, true);
      write_attr(g.id, path, "domain_min", {s.domain_min[0], s.domain_min[1], s.domain_min[2]}, false);
      write_attr(g.id, path, "domain_max", {s.domain_max[0], s.domain_max[1], s.domain_max[2]}, false);
    }
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace mlfb::piv::detail
