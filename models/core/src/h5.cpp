#include "mlfb/core/h5.hpp"

#include <hdf5.h>

#include <algorithm>
#include <functional>
#include <numeric>
#include <stdexcept>
#include <type_traits>

#include <fmt/format.h>

#include "mlfb/core/error.hpp"
#include "mlfb/core/rundir.hpp"

namespace fs = std::filesystem;

namespace mlfb::h5 {

static_assert(std::is_same_v<hid_t, std::int64_t>, "mlfb::h5 stores hid_t as int64_t (HDF5 >= 1.10)");

namespace {

/// Owns one HDF5 identifier and closes it with `closer`.
class Hid {
 public:
  Hid(hid_t id, herr_t (*closer)(hid_t)) : id_(id), closer_(closer) {}
  ~Hid() {
    if (id_ >= 0) closer_(id_);
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*closer_)(hid_t);
};

void quiet_errors() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

template <class T>
hid_t mem_type() {
  if constexpr (std::is_same_v<T, double>) return H5T_NATIVE_DOUBLE;
  if constexpr (std::is_same_v<T, std::int64_t>) return H5T_NATIVE_INT64;
  if constexpr (std::is_same_v<T, std::uint64_t>) return H5T_NATIVE_UINT64;
  if constexpr (std::is_same_v<T, std::uint8_t>) return H5T_NATIVE_UINT8;
}

/// File type with explicit byte order, so files do not depend on the host.
template <class T>
hid_t file_type() {
  if constexpr (std::is_same_v<T, double>) return H5T_IEEE_F64LE;
  if constexpr (std::is_same_v<T, std::int64_t>) return H5T_STD_I64LE;
  if constexpr (std::is_same_v<T, std::uint64_t>) return H5T_STD_U64LE;
  if constexpr (std::is_same_v<T, std::uint8_t>) return H5T_STD_U8LE;
}

std::string join_path(const std::string& base, std::string_view rel) {
  if (!rel.empty() && rel.front() == '/') return std::string(rel);
  if (rel.empty() || rel == ".") return base;
  std::string out = base;
  if (out.empty() || out.back() != '/') out.push_back('/');
  out.append(rel.data(), rel.size());
  return out;
}

Hid gcpl() {
  hid_t p = H5Pcreate(H5P_GROUP_CREATE);
  H5Pset_obj_track_times(p, false);
  return Hid(p, H5Pclose);
}

Hid dcpl() {
  hid_t p = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_obj_track_times(p, false);
  return Hid(p, H5Pclose);
}

}  // namespace

Node::Node(std::int64_t id, std::string file, std::string path)
    : id_(id), file_(std::move(file)), path_(std::move(path)) {}

Node::Node(Node&& o) noexcept : id_(o.id_), file_(std::move(o.file_)), path_(std::move(o.path_)) {
  o.id_ = -1;
}

Node& Node::operator=(Node&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0 && H5Iget_type(id_) == H5I_GROUP) H5Gclose(id_);
    id_ = o.id_;
    file_ = std::move(o.file_);
    path_ = std::move(o.path_);
    o.id_ = -1;
  }
  return *this;
}

Node::~Node() {
  if (id_ >= 0 && H5Iget_type(id_) == H5I_GROUP) H5Gclose(id_);
}

std::string Node::where(std::string_view path) const {
  return file_ + ":" + join_path(path_, path);
}

bool Node::exists(std::string_view path) const {
  std::string full = join_path(path_, path);
  if (full == "/") return true;
  // Check each component (H5Lexists fails when an intermediate link is missing).
  std::string partial;
  std::size_t pos = 1;
  while (pos <= full.size()) {
    std::size_t next = full.find('/', pos);
    if (next == std::string::npos) next = full.size();
    partial = full.substr(0, next);
    if (H5Lexists(id_, partial.c_str(), H5P_DEFAULT) <= 0) return false;
    pos = next + 1;
  }
  return true;
}

Node Node::group(std::string_view path) {
  std::string full = join_path(path_, path);
  Hid plist = gcpl();
  std::size_t pos = 1;
  while (pos <= full.size()) {
    std::size_t next = full.find('/', pos);
    if (next == std::string::npos) next = full.size();
    std::string partial = full.substr(0, next);
    if (!partial.empty() && partial != "/" && H5Lexists(id_, partial.c_str(), H5P_DEFAULT) <= 0) {
      hid_t g = H5Gcreate2(id_, partial.c_str(), H5P_DEFAULT, plist.get(), H5P_DEFAULT);
      if (g < 0) throw std::runtime_error(where(partial) + ": cannot create group");
      H5Gclose(g);
    }
    pos = next + 1;
  }
  return open_group(full);
}

Node Node::open_group(std::string_view path) const {
  std::string full = join_path(path_, path);
  hid_t g = H5Gopen2(id_, full.c_str(), H5P_DEFAULT);
  if (g < 0) throw std::runtime_error(where(full) + ": no such group");
  return Node(g, file_, full);
}

std::vector<std::string> Node::children() const {
  std::vector<std::string> names;
  auto cb = [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
  };
  if (H5Literate(id_, H5_INDEX_NAME, H5_ITER_INC, nullptr, cb, &names) < 0)
    throw std::runtime_error(where(".") + ": cannot list group");
  return names;
}

template <Element T>
void Node::write(std::string_view path, std::span<const T> data, const Shape& shape) {
  std::string full = join_path(path_, path);
  std::uint64_t count = std::accumulate(shape.begin(), shape.end(), std::uint64_t{1}, std::multiplies<>());
  if (count != data.size())
    throw std::runtime_error(
        fmt::format("{}: shape has {} elements but {} values were given", where(full), count, data.size()));
  if (auto slash = full.rfind('/'); slash != std::string::npos && slash > 0) group(full.substr(0, slash));
  std::vector<hsize_t> dims(shape.begin(), shape.end());
  Hid space(shape.empty() ? H5Screate(H5S_SCALAR)
                          : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
            H5Sclose);
  Hid plist = dcpl();
  Hid ds(H5Dcreate2(id_, full.c_str(), file_type<T>(), space.get(), H5P_DEFAULT, plist.get(), H5P_DEFAULT),
         H5Dclose);
  if (!ds.ok()) throw std::runtime_error(where(full) + ": cannot create dataset (exists already?)");
  if (count > 0 && H5Dwrite(ds.get(), mem_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0)
    throw std::runtime_error(where(full) + ": cannot write dataset");
}

Shape Node::shape(std::string_view path) const {
  std::string full = join_path(path_, path);
  Hid ds(H5Dopen2(id_, full.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) throw std::runtime_error(where(full) + ": no such dataset");
  Hid space(H5Dget_space(ds.get()), H5Sclose);
  int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) throw std::runtime_error(where(full) + ": cannot read dataspace");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return Shape(dims.begin(), dims.end());
}

template <Element T>
std::vector<T> Node::read(std::string_view path, Shape* shape_out) const {
  std::string full = join_path(path_, path);
  Shape sh = shape(full);
  std::uint64_t count = std::accumulate(sh.begin(), sh.end(), std::uint64_t{1}, std::multiplies<>());
  Hid ds(H5Dopen2(id_, full.c_str(), H5P_DEFAULT), H5Dclose);
  std::vector<T> out(count);
  if (count > 0 && H5Dread(ds.get(), mem_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw std::runtime_error(where(full) + ": cannot read dataset as the requested type");
  if (shape_out != nullptr) *shape_out = sh;
  return out;
}

void Node::write_strings(std::string_view path, const std::vector<std::string>& data) {
  std::string full = join_path(path_, path);
  std::size_t width = 1;
  for (const auto& s : data) width = std::max(width, s.size());
  std::string buf(width * data.size(), '\0');
  for (std::size_t i = 0; i < data.size(); ++i)
    std::copy(data[i].begin(), data[i].end(), buf.begin() + i * width);
  if (auto slash = full.rfind('/'); slash != std::string::npos && slash > 0) group(full.substr(0, slash));
  Hid type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), width);
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  const hsize_t dim = data.size();
  Hid space(H5Screate_simple(1, &dim, nullptr), H5Sclose);
  Hid plist = dcpl();
  Hid ds(H5Dcreate2(id_, full.c_str(), type.get(), space.get(), H5P_DEFAULT, plist.get(), H5P_DEFAULT),
         H5Dclose);
  if (!ds.ok()) throw std::runtime_error(where(full) + ": cannot create dataset (exists already?)");
  if (!data.empty() && H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    throw std::runtime_error(where(full) + ": cannot write dataset");
}

std::vector<std::string> Node::read_strings(std::string_view path) const {
  std::string full = join_path(path_, path);
  Hid ds(H5Dopen2(id_, full.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) throw std::runtime_error(where(full) + ": no such dataset");
  Hid type(H5Dget_type(ds.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING || H5Tis_variable_str(type.get()) > 0)
    throw std::runtime_error(where(full) + ": not a dataset of fixed-length strings");
  Hid space(H5Dget_space(ds.get()), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) throw std::runtime_error(where(full) + ": cannot read dataspace");
  const std::size_t width = H5Tget_size(type.get());
  std::string buf(width * static_cast<std::size_t>(n), '\0');
  if (n > 0 && H5Dread(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    throw std::runtime_error(where(full) + ": cannot read dataset");
  std::vector<std::string> out;
  out.reserve(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
    std::string s = buf.substr(i * width, width);
    if (auto z = s.find('\0'); z != std::string::npos) s.resize(z);
    out.push_back(std::move(s));
  }
  return out;
}

template void Node::write<double>(std::string_view, std::span<const double>, const Shape&);
template void Node::write<std::int64_t>(std::string_view, std::span<const std::int64_t>, const Shape&);
template void Node::write<std::uint64_t>(std::string_view, std::span<const std::uint64_t>, const Shape&);
template void Node::write<std::uint8_t>(std::string_view, std::span<const std::uint8_t>, const Shape&);
template std::vector<double> Node::read<double>(std::string_view, Shape*) const;
template std::vector<std::int64_t> Node::read<std::int64_t>(std::string_view, Shape*) const;
template std::vector<std::uint64_t> Node::read<std::uint64_t>(std::string_view, Shape*) const;
template std::vector<std::uint8_t> Node::read<std::uint8_t>(std::string_view, Shape*) const;

namespace {

/// Opens object `full` (group or dataset) for attribute access.
Hid open_object(hid_t loc, const std::string& full, const std::string& where) {
  hid_t o = H5Oopen(loc, full.c_str(), H5P_DEFAULT);
  if (o < 0) throw std::runtime_error(where + ": no such object");
  return Hid(o, H5Oclose);
}

void write_attr(hid_t loc, const std::string& full, std::string_view name, hid_t ftype, hid_t mtype,
                const void* value, const std::string& where) {
  Hid obj = open_object(loc, full, where);
  std::string n(name);
  if (H5Aexists(obj.get(), n.c_str()) > 0) H5Adelete(obj.get(), n.c_str());
  Hid space(H5Screate(H5S_SCALAR), H5Sclose);
  Hid attr(H5Acreate2(obj.get(), n.c_str(), ftype, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.ok() || H5Awrite(attr.get(), mtype, value) < 0)
    throw std::runtime_error(where + ": cannot write attribute '" + n + "'");
}

Hid open_attr(hid_t loc, const std::string& full, std::string_view name, const std::string& where) {
  Hid obj = open_object(loc, full, where);
  std::string n(name);
  hid_t a = H5Aopen(obj.get(), n.c_str(), H5P_DEFAULT);
  if (a < 0) throw std::runtime_error(where + ": no attribute '" + n + "'");
  return Hid(a, H5Aclose);
}

template <class T>
T read_num_attr(hid_t loc, const std::string& full, std::string_view name, const std::string& where) {
  Hid attr = open_attr(loc, full, name, where);
  T v{};
  if (H5Aread(attr.get(), mem_type<T>(), &v) < 0)
    throw std::runtime_error(where + ": attribute '" + std::string(name) + "' is not numeric");
  return v;
}

}  // namespace

void Node::set_attr(std::string_view path, std::string_view name, std::string_view value) {
  std::string full = join_path(path_, path);
  Hid type(H5Tcopy(H5T_C_S1), H5Tclose);
  // Fixed-length, NUL-terminated; size at least 1 so that "" is representable.
  std::string buf(value);
  buf.push_back('\0');
  H5Tset_size(type.get(), buf.size());
  H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  write_attr(id_, full, name, type.get(), type.get(), buf.data(), where(full));
}

void Node::set_attr(std::string_view path, std::string_view name, double value) {
  std::string full = join_path(path_, path);
  write_attr(id_, full, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value, where(full));
}

void Node::set_attr(std::string_view path, std::string_view name, std::int64_t value) {
  std::string full = join_path(path_, path);
  write_attr(id_, full, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value, where(full));
}

void Node::set_attr(std::string_view path, std::string_view name, std::uint64_t value) {
  std::string full = join_path(path_, path);
  write_attr(id_, full, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &value, where(full));
}

std::string Node::attr_text(std::string_view path, std::string_view name) const {
  std::string full = join_path(path_, path);
  Hid attr = open_attr(id_, full, name, where(full));
  Hid ftype(H5Aget_type(attr.get()), H5Tclose);
  if (H5Tget_class(ftype.get()) != H5T_STRING)
    throw std::runtime_error(where(full) + ": attribute '" + std::string(name) + "' is not a string");
  if (H5Tis_variable_str(ftype.get()) > 0) {
    Hid mtype(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mtype.get(), H5T_VARIABLE);
    char* s = nullptr;
    if (H5Aread(attr.get(), mtype.get(), &s) < 0)
      throw std::runtime_error(where(full) + ": cannot read attribute '" + std::string(name) + "'");
    std::string out = s != nullptr ? s : "";
    H5free_memory(s);
    return out;
  }
  std::size_t size = H5Tget_size(ftype.get());
  std::string buf(size, '\0');
  if (H5Aread(attr.get(), ftype.get(), buf.data()) < 0)
    throw std::runtime_error(where(full) + ": cannot read attribute '" + std::string(name) + "'");
  buf.resize(buf.find('\0') == std::string::npos ? buf.size() : buf.find('\0'));
  return buf;
}

double Node::attr_real(std::string_view path, std::string_view name) const {
  std::string full = join_path(path_, path);
  return read_num_attr<double>(id_, full, name, where(full));
}

std::int64_t Node::attr_int(std::string_view path, std::string_view name) const {
  std::string full = join_path(path_, path);
  return read_num_attr<std::int64_t>(id_, full, name, where(full));
}

std::uint64_t Node::attr_uint(std::string_view path, std::string_view name) const {
  std::string full = join_path(path_, path);
  return read_num_attr<std::uint64_t>(id_, full, name, where(full));
}

bool Node::has_attr(std::string_view path, std::string_view name) const {
  std::string full = join_path(path_, path);
  Hid obj = open_object(id_, full, where(full));
  return H5Aexists(obj.get(), std::string(name).c_str()) > 0;
}

std::vector<std::string> Node::attr_names(std::string_view path) const {
  std::string full = join_path(path_, path);
  Hid obj = open_object(id_, full, where(full));
  std::vector<std::string> names;
  auto cb = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
  };
  hsize_t idx = 0;
  if (H5Aiterate2(obj.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, cb, &names) < 0)
    throw std::runtime_error(where(full) + ": cannot list attributes");
  return names;
}

// ---------------------------------------------------------------------------------------------------

File::File(std::int64_t id, fs::path final_path, fs::path temp_path)
    : Node(id, final_path.string(), "/"), final_(std::move(final_path)), temp_(std::move(temp_path)) {}

File::File(File&& o) noexcept : Node(std::move(o)), final_(std::move(o.final_)), temp_(std::move(o.temp_)) {
  o.temp_.clear();
}

File& File::operator=(File&& o) noexcept {
  if (this != &o) {
    try {
      close();
    } catch (...) {
    }
    Node::operator=(std::move(o));
    final_ = std::move(o.final_);
    temp_ = std::move(o.temp_);
    o.temp_.clear();
  }
  return *this;
}

File File::create(const fs::path& path) {
  quiet_errors();
  fs::path tmp = temp_path_for(path);
  hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
  H5Pset_obj_track_times(fcpl, false);
  // Strong close: closing the file closes every object still open in it, so the data is complete on
  // disk before the rename.
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG);
  hid_t id = H5Fcreate(tmp.c_str(), H5F_ACC_EXCL, fcpl, fapl);
  H5Pclose(fapl);
  H5Pclose(fcpl);
  if (id < 0)
    throw std::runtime_error(path.string() + ": cannot create HDF5 file (temporary " + tmp.string() + ")");
  return File(id, path, tmp);
}

File File::open(const fs::path& path) {
  quiet_errors();
  MLFB_CHECK(fs::exists(path), "{}: no such file", path.string());
  MLFB_CHECK(H5Fis_hdf5(path.c_str()) > 0, "{}: not an HDF5 file", path.string());
  hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  MLFB_CHECK(id >= 0, "{}: cannot open HDF5 file", path.string());
  return File(id, path, {});
}

void File::flush() {
  if (id_ >= 0 && H5Fflush(id_, H5F_SCOPE_GLOBAL) < 0) throw std::runtime_error(file_ + ": cannot flush");
}

void File::close() {
  if (id_ < 0) return;
  hid_t id = id_;
  id_ = -1;
  if (H5Fclose(id) < 0) throw std::runtime_error(file_ + ": cannot close HDF5 file");
  if (!temp_.empty()) {
    fs::path tmp = std::move(temp_);
    temp_.clear();
    fsync_path(tmp);
    commit_rename(tmp, final_);
  }
}

void File::discard() {
  if (id_ >= 0) H5Fclose(id_);
  id_ = -1;
  if (!temp_.empty()) {
    std::error_code ec;
    fs::remove(temp_, ec);
    temp_.clear();
  }
}

File::~File() {
  try {
    close();
  } catch (...) {
    // A destructor cannot report; the temporary stays for inspection.
  }
}

}  // namespace mlfb::h5
