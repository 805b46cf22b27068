#pragma once
// Small RAII layer over the HDF5 1.10 C API, used by dataset.cpp only (not a public interface).
// Every failing call throws dpga::Error with one line naming the object; HDF5's own error-stack
// printing is switched off so that bad input never spills a multi-line trace.
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

namespace dpga::data::h5 {

// Owns one HDF5 identifier (file, group, dataset, dataspace, datatype, property list or
// attribute) and releases it with H5Idec_ref.
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  ~Handle() { reset(); }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();
  // Closes a file explicitly and reports a failed flush (disk full) as an error.
  void close_file(const std::string& what);

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// Switches off HDF5's automatic error printing (idempotent).
void silence_errors();

// Checks an HDF5 return value (negative = failure).
hid_t check(hid_t id, const std::string& what);
void check_status(herr_t status, const std::string& what);

bool link_exists(hid_t loc, const std::string& path);
bool attr_exists(hid_t loc, const std::string& name);

Handle create_group(hid_t loc, const std::string& name);
Handle open_group(hid_t loc, const std::string& name);

// Writes a dataset of `dims` from `data` with the given native type. chunk/deflate: optional
// chunk dims (same rank) and deflate level (0 = no compression).
void write_dataset(hid_t loc, const std::string& name, hid_t mem_type, const std::vector<hsize_t>& dims,
                   const void* data, const std::vector<hsize_t>& chunk = {}, int deflate = 0);

// Dataset dims (rank = size of the vector).
std::vector<hsize_t> dataset_dims(hid_t loc, const std::string& name);
// Reads the whole dataset converted to the given native type into `out` (sized by the caller).
void read_dataset(hid_t loc, const std::string& name, hid_t mem_type, void* out);
// Class of the stored element type (H5T_INTEGER, H5T_FLOAT, ...).
H5T_class_t dataset_type_class(hid_t loc, const std::string& name);

// Attributes: scalars, 1-D arrays and UTF-8 strings (variable length when written; fixed or
// variable length accepted when read, as h5py may write either).
void write_attr_i64(hid_t loc, const std::string& name, int64_t v);
void write_attr_u64(hid_t loc, const std::string& name, uint64_t v);
void write_attr_f64(hid_t loc, const std::string& name, double v);
void write_attr_string(hid_t loc, const std::string& name, const std::string& v);
void write_attr_strings(hid_t loc, const std::string& name, const std::vector<std::string>& v);
void write_attr_u8s(hid_t loc, const std::string& name, const std::vector<uint8_t>& v);

int64_t read_attr_i64(hid_t loc, const std::string& name);
uint64_t read_attr_u64(hid_t loc, const std::string& name);
double read_attr_f64(hid_t loc, const std::string& name);
std::string read_attr_string(hid_t loc, const std::string& name);
std::vector<std::string> read_attr_strings(hid_t loc, const std::string& name);
std::vector<uint8_t> read_attr_u8s(hid_t loc, const std::string& name);

// "12x7" for error messages.
std::string dims_to_string(const std::vector<hsize_t>& dims);

}  // namespace dpga::data::h5
