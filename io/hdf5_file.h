// A small typed layer over the HDF5 C++ API: datasets of numbers and strings, attributes,
// gzip, chunked append. HDF5 headers stay in hdf5_file.cc. Every error names the file and the
// dataset. Files are written without timestamps so the same content gives the same bytes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

namespace ngdf {

using Shape = std::vector<uint64_t>;

// True once a file could not be closed (a write failed on a full disk): HDF5 keeps its id, and
// the library's own cleanup at exit (H5close) crashes on it (HDF5 1.10.8). A command that sees
// this ends by std::_Exit after flushing its output, with every other file already closed.
bool Hdf5HasUnclosableFiles();

// Runs `read_in_child` (the reader the caller will run next) in a forked child process, or
// without one reads every dataset and attribute there, so that a crash or hang inside libhdf5
// on a corrupt or crafted file (Debian 12's 1.10.8 has such bugs: out-of-bounds and overlapping
// memcpy in H5HG_read, a use-after-free, found by the hdf5_raw fuzz target) becomes an
// InputError naming the file instead of ending the command. An ngdf error thrown by
// `read_in_child` is not reported here: the caller's own read throws it again, with its message.
// For files from outside the workspace (ACRONYM grasp files, model and encoder files a user
// names, `ngdf inspect`); a workspace's own files are trusted. A no-op where forked children are
// not safe (ForkedChildrenAreSafe("NGDF_HDF5_PROBE_FORK")) and inside the probing child itself.
void ProbeUntrustedHdf5(const std::filesystem::path& path, const std::function<void()>& read_in_child = {},
                        int timeout_seconds = 120);

// `read()` for a file from outside the workspace: run first in a child (ProbeUntrustedHdf5),
// then here. The child is a fork of this process, so the second run meets the same library
// state and the same bytes; a crash the child met becomes an InputError before it is run here.
template <typename Read>
auto ReadUntrustedHdf5(const std::filesystem::path& path, Read&& read, int timeout_seconds = 120) -> decltype(read()) {
  ProbeUntrustedHdf5(
      path, [&read] { (void)read(); }, timeout_seconds);
  return read();
}

// The product of `factors`, or UINT64_MAX where it would overflow: size arithmetic on shapes and
// counts read from untrusted files never wraps to a small number.
inline uint64_t SaturatingProduct(std::initializer_list<uint64_t> factors) {
  uint64_t product = 1;
  for (uint64_t f : factors) {
    if (f != 0 && product > UINT64_MAX / f) return UINT64_MAX;
    product *= f;
  }
  return product;
}

struct DatasetOptions {
  int gzip_level = 4;       // 0 = no compression
  uint64_t chunk_rows = 0;  // 0 = automatic (about 1 MiB chunks) when compressing
};
// Uncompressed and contiguous: network tensors and short logs.
inline DatasetOptions UncompressedDataset() { return DatasetOptions{0, 0}; }

// What a dataset or attribute stores, for readers that take any file (Python's ngdf.read).
// H5File below reads and writes double, float, int8_t, uint8_t, int32_t and int64_t
// (explicitly instantiated in the .cc).
struct ElementType {
  enum class Class { kFloat, kSignedInteger, kUnsignedInteger, kString, kOther };
  Class type_class = Class::kOther;
  size_t bytes = 0;  // of one element (0 for variable-length strings)
};

class H5File {
 public:
  enum class Mode { kRead, kReadWrite, kCreate };

  H5File(const std::filesystem::path& path, Mode mode);
  ~H5File();
  H5File(H5File&&) noexcept;
  H5File& operator=(H5File&&) noexcept;

  const std::filesystem::path& path() const { return path_; }
  void Close();
  // Flushes HDF5's buffers to the operating system.
  void Flush();

  bool Exists(const std::string& name) const;  // dataset or group, "a/b/c"
  // Removes the link `name` (a dataset or group); InputError when it does not exist.
  void Unlink(const std::string& name);
  bool IsDataset(const std::string& name) const;
  Shape DatasetShape(const std::string& name) const;
  // The dataset's shape, after checking that it has `rank` dimensions: InputError naming the
  // file, the dataset, its shape and the rank expected otherwise (a scalar where a list belongs).
  Shape CheckedShape(const std::string& name, size_t rank) const;
  ElementType DatasetType(const std::string& name) const;
  ElementType AttributeType(const std::string& object, const std::string& key) const;
  // Names of the members of a group ("" or "/" = root).
  std::vector<std::string> List(const std::string& group) const;

  template <typename T>
  void Write(const std::string& name, const T* data, const Shape& shape, const DatasetOptions& options = {});
  template <typename T>
  void Write(const std::string& name, const std::vector<T>& data, const Shape& shape,
             const DatasetOptions& options = {}) {
    Write(name, data.data(), shape, options);
  }
  template <typename T>
  void WriteScalar(const std::string& name, T value);
  void WriteString(const std::string& name, const std::string& value);

  // Reads with conversion to T. `shape` receives the dataset's shape when not null.
  template <typename T>
  std::vector<T> Read(const std::string& name, Shape* shape = nullptr) const;
  // Rows [first, first + rows) of a dataset along its first dimension (the whole of the other
  // dimensions), with conversion to T; a range beyond the stored rows is an InputError.
  template <typename T>
  std::vector<T> ReadRows(const std::string& name, uint64_t first, uint64_t rows) const;
  template <typename T>
  T ReadScalar(const std::string& name) const;  // also accepts a one-element dataset
  std::string ReadString(const std::string& name) const;

  // Extendible dataset of rows shaped row_shape, grown by Append.
  template <typename T>
  void CreateAppendable(const std::string& name, const Shape& row_shape, const DatasetOptions& options = {});
  template <typename T>
  void Append(const std::string& name, const T* rows, uint64_t count);

  // Attributes on a group or dataset ("" = root).
  void SetAttribute(const std::string& object, const std::string& key, const std::string& value);
  void SetAttribute(const std::string& object, const std::string& key, int64_t value);
  void SetAttribute(const std::string& object, const std::string& key, double value);
  bool HasAttribute(const std::string& object, const std::string& key) const;
  std::string GetStringAttribute(const std::string& object, const std::string& key) const;
  int64_t GetIntAttribute(const std::string& object, const std::string& key) const;
  double GetDoubleAttribute(const std::string& object, const std::string& key) const;
  std::vector<std::string> AttributeNames(const std::string& object) const;

 private:
  struct Impl;
  // The attribute `key` of `object` (which must exist) handed to read(H5::Attribute&), under the
  // library lock, libhdf5's errors made this file's InputError (io/hdf5_file.cc).
  template <typename Reader>
  auto ReadExistingAttribute(const std::string& object, const std::string& key, Reader read) const;
  // A scalar attribute written by write(H5::H5Object&) in place of any old one, under the same lock.
  template <typename Writer>
  void ReplaceAttribute(const std::string& object, const std::string& key, Writer write);
  std::filesystem::path path_;
  std::unique_ptr<Impl> impl_;
};

// Product of the dimensions.
uint64_t ElementCount(const Shape& shape);
std::string ShapeToString(const Shape& shape);

}  // namespace ngdf
