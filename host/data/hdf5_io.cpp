#include "data/hdf5_io.h"

#include <algorithm>
#include <mutex>

#include "util/error.h"

namespace dpga::data::h5 {

namespace {
// Name of an object for messages ("/data/demo_3").
std::string object_name(hid_t loc) {
  char buf[512];
  ssize_t n = H5Iget_name(loc, buf, sizeof buf);
  if (n <= 0) return "?";
  return std::string(buf, static_cast<size_t>(std::min<ssize_t>(n, sizeof buf - 1)));
}
std::string child_name(hid_t loc, const std::string& name) {
  std::string parent = object_name(loc);
  return parent == "/" ? "/" + name : parent + "/" + name;
}
Handle scalar_space() { return Handle(check(H5Screate(H5S_SCALAR), "H5Screate")); }
Handle vector_space(size_t n) {
  if (n == 0) return Handle(check(H5Screate(H5S_NULL), "H5Screate"));
  hsize_t d = n;
  return Handle(check(H5Screate_simple(1, &d, nullptr), "H5Screate_simple"));
}
Handle utf8_vlen_type() {
  Handle t(check(H5Tcopy(H5T_C_S1), "H5Tcopy"));
  check_status(H5Tset_size(t.get(), H5T_VARIABLE), "H5Tset_size");
  check_status(H5Tset_cset(t.get(), H5T_CSET_UTF8), "H5Tset_cset");
  return t;
}
void write_attr_raw(hid_t loc, const std::string& name, hid_t type, hid_t space, const void* data) {
  if (attr_exists(loc, name)) check_status(H5Adelete(loc, name.c_str()), "H5Adelete " + name);
  Handle a(check(H5Acreate2(loc, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT),
                 "cannot create attribute '" + name + "' on " + object_name(loc)));
  if (H5Sget_simple_extent_type(space) == H5S_NULL) return;  // an empty array has nothing to write
  check_status(H5Awrite(a.get(), type, data), "cannot write attribute '" + name + "' on " + object_name(loc));
}
Handle open_attr(hid_t loc, const std::string& name) {
  if (!attr_exists(loc, name)) throw Error(object_name(loc) + " has no attribute '" + name + "'");
  return Handle(check(H5Aopen(loc, name.c_str(), H5P_DEFAULT),
                      "cannot open attribute '" + name + "' of " + object_name(loc)));
}
// Number of elements of an attribute (scalar = 1, null = 0).
hssize_t attr_elements(hid_t attr, const std::string& what) {
  Handle space(check(H5Aget_space(attr), what));
  if (H5Sget_simple_extent_type(space.get()) == H5S_NULL) return 0;
  return H5Sget_simple_extent_npoints(space.get());
}
template <typename T>
T read_scalar_attr(hid_t loc, const std::string& name, hid_t mem_type) {
  Handle a = open_attr(loc, name);
  const std::string what = "attribute '" + name + "' of " + object_name(loc);
  if (attr_elements(a.get(), what) != 1) throw Error(what + " is not a scalar");
  Handle ft(check(H5Aget_type(a.get()), what));
  H5T_class_t cls = H5Tget_class(ft.get());
  if (cls != H5T_INTEGER && cls != H5T_FLOAT) throw Error(what + " is not a number");
  T v{};
  check_status(H5Aread(a.get(), mem_type, &v), "cannot read " + what);
  return v;
}
}  // namespace

void Handle::reset() {
  if (id_ >= 0) H5Idec_ref(id_);
  id_ = H5I_INVALID_HID;
}

void Handle::close_file(const std::string& what) {
  if (id_ < 0) return;
  hid_t id = id_;
  id_ = H5I_INVALID_HID;
  if (H5Fclose(id) < 0) throw Error("cannot close '" + what + "' (disk full?)");
}

void silence_errors() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) throw Error(what);
  return id;
}
void check_status(herr_t status, const std::string& what) {
  if (status < 0) throw Error(what);
}

bool link_exists(hid_t loc, const std::string& path) {
  // H5Lexists needs every intermediate link to exist: walk the components.
  std::string sofar;
  size_t start = 0;
  while (start <= path.size()) {
    size_t slash = path.find('/', start);
    std::string part = path.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    sofar += (sofar.empty() ? "" : "/") + part;
    if (H5Lexists(loc, sofar.c_str(), H5P_DEFAULT) <= 0) return false;
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return true;
}

bool attr_exists(hid_t loc, const std::string& name) { return H5Aexists(loc, name.c_str()) > 0; }

Handle create_group(hid_t loc, const std::string& name) {
  return Handle(check(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                      "cannot create group " + child_name(loc, name)));
}

Handle open_group(hid_t loc, const std::string& name) {
  if (!link_exists(loc, name)) throw Error(child_name(loc, name) + " is missing");
  Handle g(check(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), "cannot open group " + child_name(loc, name)));
  return g;
}

void write_dataset(hid_t loc, const std::string& name, hid_t mem_type, const std::vector<hsize_t>& dims,
                   const void* data, const std::vector<hsize_t>& chunk, int deflate) {
  const std::string what = child_name(loc, name);
  Handle space(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "dataspace of " + what));
  Handle dcpl(check(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate"));
  bool nonempty = true;
  for (hsize_t d : dims) nonempty = nonempty && d > 0;
  if (!chunk.empty() && nonempty) {
    check_status(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()), "chunking of " + what);
    if (deflate > 0) check_status(H5Pset_deflate(dcpl.get(), static_cast<unsigned>(deflate)), "deflate of " + what);
  }
  Handle ds(check(H5Dcreate2(loc, name.c_str(), mem_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                  "cannot create dataset " + what));
  if (nonempty)
    check_status(H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
                 "cannot write dataset " + what + " (disk full?)");
}

std::vector<hsize_t> dataset_dims(hid_t loc, const std::string& name) {
  const std::string what = child_name(loc, name);
  if (!link_exists(loc, name)) throw Error(what + " is missing");
  if (H5Oexists_by_name(loc, name.c_str(), H5P_DEFAULT) <= 0) throw Error(what + " is missing");
  H5O_info_t info;
  check_status(H5Oget_info_by_name(loc, name.c_str(), &info, H5P_DEFAULT), "cannot inspect " + what);
  if (info.type != H5O_TYPE_DATASET) throw Error(what + " is not a dataset");
  Handle ds(check(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "cannot open dataset " + what));
  Handle space(check(H5Dget_space(ds.get()), "dataspace of " + what));
  int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) throw Error("cannot read the shape of " + what);
  std::vector<hsize_t> dims(static_cast<size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

H5T_class_t dataset_type_class(hid_t loc, const std::string& name) {
  const std::string what = child_name(loc, name);
  Handle ds(check(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "cannot open dataset " + what));
  Handle t(check(H5Dget_type(ds.get()), "type of " + what));
  return H5Tget_class(t.get());
}

void read_dataset(hid_t loc, const std::string& name, hid_t mem_type, void* out) {
  const std::string what = child_name(loc, name);
  Handle ds(check(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "cannot open dataset " + what));
  Handle space(check(H5Dget_space(ds.get()), "dataspace of " + what));
  if (H5Sget_simple_extent_npoints(space.get()) == 0) return;
  check_status(H5Dread(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out),
               "cannot read dataset " + what + " (corrupted or truncated file?)");
}

void write_attr_i64(hid_t loc, const std::string& name, int64_t v) {
  Handle s = scalar_space();
  write_attr_raw(loc, name, H5T_NATIVE_INT64, s.get(), &v);
}
void write_attr_u64(hid_t loc, const std::string& name, uint64_t v) {
  Handle s = scalar_space();
  write_attr_raw(loc, name, H5T_NATIVE_UINT64, s.get(), &v);
}
void write_attr_f64(hid_t loc, const std::string& name, double v) {
  Handle s = scalar_space();
  write_attr_raw(loc, name, H5T_NATIVE_DOUBLE, s.get(), &v);
}
void write_attr_string(hid_t loc, const std::string& name, const std::string& v) {
  Handle s = scalar_space();
  Handle t = utf8_vlen_type();
  const char* p = v.c_str();
  write_attr_raw(loc, name, t.get(), s.get(), &p);
}
void write_attr_strings(hid_t loc, const std::string& name, const std::vector<std::string>& v) {
  Handle s = vector_space(v.size());
  Handle t = utf8_vlen_type();
  std::vector<const char*> ptrs;
  for (const std::string& x : v) ptrs.push_back(x.c_str());
  write_attr_raw(loc, name, t.get(), s.get(), ptrs.data());
}
void write_attr_u8s(hid_t loc, const std::string& name, const std::vector<uint8_t>& v) {
  Handle s = vector_space(v.size());
  write_attr_raw(loc, name, H5T_NATIVE_UINT8, s.get(), v.data());
}

int64_t read_attr_i64(hid_t loc, const std::string& name) { return read_scalar_attr<int64_t>(loc, name, H5T_NATIVE_INT64); }
uint64_t read_attr_u64(hid_t loc, const std::string& name) {
  return read_scalar_attr<uint64_t>(loc, name, H5T_NATIVE_UINT64);
}
double read_attr_f64(hid_t loc, const std::string& name) { return read_scalar_attr<double>(loc, name, H5T_NATIVE_DOUBLE); }

std::vector<std::string> read_attr_strings(hid_t loc, const std::string& name) {
  Handle a = open_attr(loc, name);
  const std::string what = "attribute '" + name + "' of " + object_name(loc);
  Handle ft(check(H5Aget_type(a.get()), what));
  if (H5Tget_class(ft.get()) != H5T_STRING) throw Error(what + " is not a string");
  hssize_t n = attr_elements(a.get(), what);
  std::vector<std::string> out;
  if (n <= 0) return out;
  if (H5Tis_variable_str(ft.get()) > 0) {
    Handle mt = utf8_vlen_type();
    std::vector<char*> ptrs(static_cast<size_t>(n), nullptr);
    check_status(H5Aread(a.get(), mt.get(), ptrs.data()), "cannot read " + what);
    for (char* p : ptrs) out.emplace_back(p ? p : "");
    Handle space(check(H5Aget_space(a.get()), what));
    H5Dvlen_reclaim(mt.get(), space.get(), H5P_DEFAULT, ptrs.data());
  } else {
    size_t len = H5Tget_size(ft.get());
    Handle mt(check(H5Tcopy(ft.get()), "H5Tcopy"));
    std::vector<char> buf(len * static_cast<size_t>(n) + 1, '\0');
    check_status(H5Aread(a.get(), mt.get(), buf.data()), "cannot read " + what);
    for (hssize_t i = 0; i < n; ++i) {
      const char* p = buf.data() + static_cast<size_t>(i) * len;
      size_t l = 0;
      while (l < len && p[l] != '\0') ++l;  // fixed-length strings are NUL- or space-padded
      std::string s(p, l);
      while (!s.empty() && s.back() == ' ') s.pop_back();
      out.push_back(s);
    }
  }
  return out;
}

std::string read_attr_string(hid_t loc, const std::string& name) {
  std::vector<std::string> v = read_attr_strings(loc, name);
  if (v.size() != 1) throw Error("attribute '" + name + "' of " + object_name(loc) + " is not a single string");
  return v[0];
}

std::vector<uint8_t> read_attr_u8s(hid_t loc, const std::string& name) {
  Handle a = open_attr(loc, name);
  const std::string what = "attribute '" + name + "' of " + object_name(loc);
  Handle ft(check(H5Aget_type(a.get()), what));
  if (H5Tget_class(ft.get()) != H5T_INTEGER) throw Error(what + " is not an integer array");
  hssize_t n = attr_elements(a.get(), what);
  std::vector<uint8_t> out(static_cast<size_t>(std::max<hssize_t>(n, 0)));
  if (n > 0) check_status(H5Aread(a.get(), H5T_NATIVE_UINT8, out.data()), "cannot read " + what);
  return out;
}

std::string dims_to_string(const std::vector<hsize_t>& dims) {
  std::string s;
  for (size_t i = 0; i < dims.size(); ++i) s += (i ? "x" : "") + std::to_string(dims[i]);
  return dims.empty() ? "scalar" : s;
}

}  // namespace dpga::data::h5
