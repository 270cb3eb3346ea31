#include "io/hdf5_file.h"

#include <limits>

#include <H5Cpp.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <mutex>
#include <sstream>
#include <type_traits>
#include <utility>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/hdf5_impl.h"

namespace ngdf {

std::recursive_mutex& Hdf5LibraryMutex() {
  static std::recursive_mutex mutex;
  return mutex;
}

namespace fs = std::filesystem;
using hdf5_detail::Normalize;
using hdf5_detail::ObjectHolder;

namespace {

// The memory type of T and its little-endian file type, so files are the same on every machine.
template <typename T>
std::pair<const H5::PredType&, const H5::PredType&> Types() {
  using P = H5::PredType;
  if constexpr (std::is_same_v<T, double>) {
    return {P::NATIVE_DOUBLE, P::IEEE_F64LE};
  } else if constexpr (std::is_same_v<T, float>) {
    return {P::NATIVE_FLOAT, P::IEEE_F32LE};
  } else if constexpr (std::is_same_v<T, int8_t>) {
    return {P::NATIVE_INT8, P::STD_I8LE};
  } else if constexpr (std::is_same_v<T, uint8_t>) {
    return {P::NATIVE_UINT8, P::STD_U8LE};
  } else if constexpr (std::is_same_v<T, int32_t>) {
    return {P::NATIVE_INT32, P::STD_I32LE};
  } else {
    static_assert(std::is_same_v<T, int64_t>, "no HDF5 type for this element type");
    return {P::NATIVE_INT64, P::STD_I64LE};
  }
}
template <typename T>
const H5::PredType& MemType() {
  return Types<T>().first;
}
template <typename T>
const H5::PredType& FileType() {
  return Types<T>().second;
}

std::vector<hsize_t> ToHsize(const Shape& shape) { return std::vector<hsize_t>(shape.begin(), shape.end()); }

H5::DataSpace MakeSpace(const Shape& shape) {
  if (shape.empty()) return H5::DataSpace(H5S_SCALAR);
  const auto dims = ToHsize(shape);
  return H5::DataSpace(static_cast<int>(dims.size()), dims.data());
}

Shape SpaceShape(const H5::DataSpace& space) {
  const int rank = space.getSimpleExtentNdims();
  std::vector<hsize_t> dims(static_cast<size_t>(rank));
  if (rank > 0) space.getSimpleExtentDims(dims.data());
  return Shape(dims.begin(), dims.end());
}

}  // namespace

// Saturates at UINT64_MAX, so a corrupt shape cannot wrap around to a small count.
uint64_t ElementCount(const Shape& shape) {
  uint64_t n = 1;
  for (uint64_t d : shape) {
    if (d != 0 && n > std::numeric_limits<uint64_t>::max() / d) return std::numeric_limits<uint64_t>::max();
    n *= d;
  }
  return n;
}

std::string ShapeToString(const Shape& shape) {
  std::ostringstream out;
  out << "(";
  for (size_t i = 0; i < shape.size(); ++i) out << (i ? ", " : "") << shape[i];
  if (shape.size() == 1) out << ",";
  out << ")";
  return out.str();
}

namespace {
std::atomic<bool> g_unclosable_files{false};
}  // namespace

bool Hdf5HasUnclosableFiles() { return g_unclosable_files; }

H5File::H5File(const fs::path& path, Mode mode) : path_(path), impl_(std::make_unique<Impl>()) {
  NGDF_H5_GUARD;
  H5::Exception::dontPrint();
  if (mode != Mode::kCreate && !fs::exists(path)) throw InputError(path.string() + ": file does not exist");
  if (mode != Mode::kCreate) CheckNotSpecialFile(path, "an HDF5 file");
  try {
    if (mode == Mode::kCreate) {
      H5::FileCreatPropList fcpl;
      H5Pset_obj_track_times(fcpl.getId(), false);
      impl_->file = std::make_unique<H5::H5File>(path.string(), H5F_ACC_TRUNC, fcpl);
    } else {
      if (H5Fis_hdf5(path.c_str()) <= 0) throw H5::FileIException("H5File", "not an HDF5 file");
      impl_->file = std::make_unique<H5::H5File>(path.string(), mode == Mode::kRead ? H5F_ACC_RDONLY : H5F_ACC_RDWR);
    }
    impl_->open = true;
  } catch (const H5::Exception& e) {
    throw InputError(path.string() + ": not a readable HDF5 file (truncated or corrupt?)");
  }
}

H5File::~H5File() {
  try {
    Close();
  } catch (...) {}
}

H5File::H5File(H5File&&) noexcept = default;
H5File& H5File::operator=(H5File&&) noexcept = default;

void H5File::Close() {
  if (!impl_ || !impl_->open) return;
  NGDF_H5_GUARD;
  impl_->open = false;
  try {
    impl_->file->close();
  } catch (const H5::Exception& e) {
    // A failed H5Fclose (a full disk) can leave the id half released; H5::H5File's destructor
    // would close it again and crash, so the object is let go instead.
    (void)impl_->file.release();
    g_unclosable_files = true;
    throw InputError(path_.string() + ": cannot close (" + e.getDetailMsg() + "; is the disk full?)");
  }
}

void H5File::Flush() {
  NGDF_H5_GUARD;
  NGDF_H5_TRY
  impl_->file->flush(H5F_SCOPE_GLOBAL);
  NGDF_H5_CATCH("cannot flush")
}

void H5File::Unlink(const std::string& name) {
  NGDF_H5_GUARD;
  if (!Exists(name)) throw InputError(path_.string() + ": '" + name + "' is missing");
  if (H5Ldelete(impl_->file->getId(), Normalize(name).c_str(), H5P_DEFAULT) < 0)
    throw InputError(path_.string() + ": cannot remove '" + name + "'");
}

bool H5File::Exists(const std::string& name) const {
  NGDF_H5_GUARD;
  const std::string path = Normalize(name);
  if (path == "/") return true;
  // Check every prefix: H5Lexists fails when an intermediate group is missing.
  size_t pos = 1;
  for (;;) {
    pos = path.find('/', pos);
    const std::string prefix = path.substr(0, pos);
    if (H5Lexists(impl_->file->getId(), prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (pos == std::string::npos) return true;
    ++pos;
  }
}

bool H5File::IsDataset(const std::string& name) const {
  NGDF_H5_GUARD;
  if (!Exists(name)) return false;
  H5O_info_t info{};
  if (H5Oget_info_by_name(impl_->file->getId(), Normalize(name).c_str(), &info, H5P_DEFAULT) < 0)
    throw InputError(path_.string() + ": the header of '" + name + "' cannot be read: the file is corrupt");
  return info.type == H5O_TYPE_DATASET;
}

Shape H5File::DatasetShape(const std::string& name) const {
  NGDF_H5_GUARD;
  if (!IsDataset(name)) throw InputError(path_.string() + ": dataset '" + name + "' is missing");
  NGDF_H5_TRY
  return SpaceShape(impl_->file->openDataSet(Normalize(name)).getSpace());
  NGDF_H5_CATCH("cannot read the shape of '" << name << "'")
}

namespace {

ElementType TypeOf(const H5::DataType& type) {
  ElementType out;
  out.bytes = type.getSize();
  switch (type.getClass()) {
    case H5T_FLOAT:
      out.type_class = ElementType::Class::kFloat;
      break;
    case H5T_INTEGER:
      out.type_class = H5Tget_sign(type.getId()) == H5T_SGN_NONE ? ElementType::Class::kUnsignedInteger
                                                                 : ElementType::Class::kSignedInteger;
      break;
    case H5T_STRING:
      out.type_class = ElementType::Class::kString;
      if (H5Tis_variable_str(type.getId()) > 0) out.bytes = 0;
      break;
    default:
      out.type_class = ElementType::Class::kOther;
  }
  return out;
}

}  // namespace

ElementType H5File::DatasetType(const std::string& name) const {
  NGDF_H5_GUARD;
  if (!IsDataset(name)) throw InputError(path_.string() + ": dataset '" + name + "' is missing");
  NGDF_H5_TRY
  return TypeOf(impl_->file->openDataSet(Normalize(name)).getDataType());
  NGDF_H5_CATCH("cannot read the type of '" << name << "'")
}

ElementType H5File::AttributeType(const std::string& object, const std::string& key) const {
  NGDF_H5_GUARD;
  if (!HasAttribute(object, key))
    throw InputError(path_.string() + ": attribute '" + key + "' on '" + Normalize(object) + "' is missing");
  NGDF_H5_TRY
  ObjectHolder holder;
  return TypeOf(impl_->OpenObject(object, holder)->openAttribute(key).getDataType());
  NGDF_H5_CATCH("cannot read the type of attribute '" << key << "'")
}

Shape H5File::CheckedShape(const std::string& name, size_t rank) const {
  const Shape shape = DatasetShape(name);
  if (shape.size() != rank) {
    std::ostringstream text;
    text << path_.string() << ": dataset '" << name << "' has shape (";
    for (size_t i = 0; i < shape.size(); ++i) text << (i ? ", " : "") << shape[i];
    text << "), expected " << rank << " dimension" << (rank == 1 ? "" : "s");
    throw InputError(text.str());
  }
  return shape;
}

std::vector<std::string> H5File::List(const std::string& group) const {
  NGDF_H5_GUARD;
  NGDF_H5_TRY
  H5::Group g = impl_->file->openGroup(Normalize(group));
  std::vector<std::string> names;
  for (hsize_t i = 0; i < g.getNumObjs(); ++i) names.push_back(g.getObjnameByIdx(i));
  std::sort(names.begin(), names.end());
  return names;
  NGDF_H5_CATCH("cannot list group '" << group << "'")
}

template <typename T>
void H5File::Write(const std::string& name, const T* data, const Shape& shape, const DatasetOptions& options) {
  NGDF_H5_GUARD;
  NGDF_H5_TRY
  impl_->EnsureParents(name);
  H5::DSetCreatPropList dcpl;
  H5Pset_obj_track_times(dcpl.getId(), false);
  const uint64_t count = ElementCount(shape);
  if (!shape.empty() && count > 0 && options.gzip_level > 0) {
    auto chunk = ToHsize(shape);
    const uint64_t row_elements = count / shape[0];
    uint64_t rows = options.chunk_rows;
    if (rows == 0) rows = std::max<uint64_t>(1, (1u << 20) / (sizeof(T) * std::max<uint64_t>(1, row_elements)));
    chunk[0] = std::min<uint64_t>(rows, shape[0]);
    dcpl.setChunk(static_cast<int>(chunk.size()), chunk.data());
    dcpl.setShuffle();
    dcpl.setDeflate(options.gzip_level);
  }
  H5::DataSet ds = impl_->file->createDataSet(Normalize(name), FileType<T>(), MakeSpace(shape), dcpl);
  if (count > 0) ds.write(data, MemType<T>());
  NGDF_H5_CATCH("cannot write dataset '" << name << "'")
}

template <typename T>
void H5File::WriteScalar(const std::string& name, T value) {
  Write<T>(name, &value, Shape{}, DatasetOptions{0, 0});
}

void H5File::WriteString(const std::string& name, const std::string& value) {
  NGDF_H5_GUARD;
  NGDF_H5_TRY
  impl_->EnsureParents(name);
  H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  type.setCset(H5T_CSET_UTF8);
  H5::DSetCreatPropList dcpl;
  H5Pset_obj_track_times(dcpl.getId(), false);
  H5::DataSet ds = impl_->file->createDataSet(Normalize(name), type, H5::DataSpace(H5S_SCALAR), dcpl);
  const char* text = value.c_str();
  ds.write(&text, type);
  NGDF_H5_CATCH("cannot write string '" << name << "'")
}

namespace {

H5::DataSet OpenNumericDataset(H5::H5File& file, const std::filesystem::path& path, const std::string& name) {
  H5::DataSet ds = file.openDataSet(Normalize(name));
  const H5T_class_t type_class = ds.getTypeClass();
  if (type_class != H5T_INTEGER && type_class != H5T_FLOAT)
    throw InputError(path.string() + ": dataset '" + name + "' is not numeric");
  return ds;
}

}  // namespace

template <typename T>
std::vector<T> H5File::Read(const std::string& name, Shape* shape) const {
  NGDF_H5_GUARD;
  if (!IsDataset(name)) throw InputError(path_.string() + ": dataset '" + name + "' is missing");
  NGDF_H5_TRY
  H5::DataSet ds = OpenNumericDataset(*impl_->file, path_, name);
  const Shape dims = SpaceShape(ds.getSpace());
  // A corrupt header can claim any size; no dataset ngdf writes comes near this.
  constexpr uint64_t kMaxBytes = uint64_t(1) << 36;  // 64 GiB
  const uint64_t count = ElementCount(dims);
  if (count > kMaxBytes / sizeof(T))
    throw InputError(path_.string() + ": dataset '" + name + "' claims shape " + ShapeToString(dims) +
                     ", more than 64 GiB: the file is corrupt");
  // Every dataset ngdf writes stores all its chunks, so the bytes on disk bound the size (gzip
  // packs at most about 1032:1): a shape that the stored bytes cannot hold is corrupt, and is
  // refused before any memory is taken for it.
  const uint64_t declared = count * ds.getDataType().getSize();
  const uint64_t stored = ds.getStorageSize();
  if (declared > (uint64_t(1) << 20) && declared / 1100 > stored)
    throw InputError(path_.string() + ": dataset '" + name + "' claims shape " + ShapeToString(dims) + " (" +
                     std::to_string(declared) + " bytes) but the file stores " + std::to_string(stored) +
                     " bytes for it: the file is corrupt");
  std::vector<T> values;
  try {
    values.resize(count);
  } catch (const std::bad_alloc&) {
    throw InputError(path_.string() + ": dataset '" + name + "' of shape " + ShapeToString(dims) +
                     " does not fit in memory");
  }
  if (!values.empty()) ds.read(values.data(), MemType<T>());
  if (shape) *shape = dims;
  return values;
  NGDF_H5_CATCH("cannot read dataset '" << name << "'")
}

template <typename T>
std::vector<T> H5File::ReadRows(const std::string& name, uint64_t first, uint64_t rows) const {
  NGDF_H5_GUARD;
  if (!IsDataset(name)) throw InputError(path_.string() + ": dataset '" + name + "' is missing");
  NGDF_H5_TRY
  H5::DataSet ds = OpenNumericDataset(*impl_->file, path_, name);
  H5::DataSpace file_space = ds.getSpace();
  const Shape dims = SpaceShape(file_space);
  if (dims.empty() || first > dims[0] || rows > dims[0] - first)
    throw InputError(path_.string() + ": dataset '" + name + "' of shape " + ShapeToString(dims) + " has no rows " +
                     std::to_string(first) + ".." + std::to_string(first + rows));
  std::vector<hsize_t> start(dims.size(), 0), count(dims.begin(), dims.end());
  start[0] = first;
  count[0] = rows;
  std::vector<T> values(ElementCount(Shape(count.begin(), count.end())));
  if (values.empty()) return values;
  file_space.selectHyperslab(H5S_SELECT_SET, count.data(), start.data());
  const H5::DataSpace memory_space(static_cast<int>(count.size()), count.data());
  ds.read(values.data(), MemType<T>(), memory_space, file_space);
  return values;
  NGDF_H5_CATCH("cannot read rows of dataset '" << name << "'")
}

template <typename T>
T H5File::ReadScalar(const std::string& name) const {
  Shape shape;
  const std::vector<T> values = Read<T>(name, &shape);
  if (values.size() != 1)
    throw InputError(path_.string() + ": dataset '" + name + "' has shape " + ShapeToString(shape) +
                     ", expected a single value");
  return values[0];
}

std::string H5File::ReadString(const std::string& name) const {
  NGDF_H5_GUARD;
  if (!IsDataset(name)) throw InputError(path_.string() + ": dataset '" + name + "' is missing");
  NGDF_H5_TRY
  H5::DataSet ds = impl_->file->openDataSet(Normalize(name));
  if (ds.getTypeClass() != H5T_STRING) throw InputError(path_.string() + ": dataset '" + name + "' is not a string");
  H5::StrType type = ds.getStrType();
  std::string value;
  ds.read(value, type);
  return value;
  NGDF_H5_CATCH("cannot read string '" << name << "'")
}

template <typename T>
void H5File::CreateAppendable(const std::string& name, const Shape& row_shape, const DatasetOptions& options) {
  NGDF_H5_GUARD;
  NGDF_H5_TRY
  impl_->EnsureParents(name);
  std::vector<hsize_t> dims{0}, max_dims{H5S_UNLIMITED}, chunk{0};
  const uint64_t row_elements = std::max<uint64_t>(1, ElementCount(row_shape));
  chunk[0] =
      options.chunk_rows > 0 ? options.chunk_rows : std::max<uint64_t>(1, (1u << 20) / (sizeof(T) * row_elements));
  for (uint64_t d : row_shape) {
    dims.push_back(d);
    max_dims.push_back(d);
    chunk.push_back(d);
  }
  H5::DataSpace space(static_cast<int>(dims.size()), dims.data(), max_dims.data());
  H5::DSetCreatPropList dcpl;
  H5Pset_obj_track_times(dcpl.getId(), false);
  dcpl.setChunk(static_cast<int>(chunk.size()), chunk.data());
  if (options.gzip_level > 0) {
    dcpl.setShuffle();
    dcpl.setDeflate(options.gzip_level);
  }
  impl_->file->createDataSet(Normalize(name), FileType<T>(), space, dcpl);
  NGDF_H5_CATCH("cannot create appendable dataset '" << name << "'")
}

template <typename T>
void H5File::Append(const std::string& name, const T* rows, uint64_t count) {
  NGDF_H5_GUARD;
  if (count == 0) return;
  NGDF_H5_TRY
  H5::DataSet ds = impl_->file->openDataSet(Normalize(name));
  std::vector<hsize_t> dims(ToHsize(SpaceShape(ds.getSpace())));
  std::vector<hsize_t> offset(dims.size(), 0), extent = dims;
  offset[0] = dims[0];
  extent[0] = count;
  dims[0] += count;
  ds.extend(dims.data());
  H5::DataSpace file_space = ds.getSpace();
  file_space.selectHyperslab(H5S_SELECT_SET, extent.data(), offset.data());
  H5::DataSpace mem_space(static_cast<int>(extent.size()), extent.data());
  ds.write(rows, MemType<T>(), mem_space, file_space);
  NGDF_H5_CATCH("cannot append to '" << name << "'")
}

#define NGDF_H5_INSTANTIATE(T)                                                                        \
  template void H5File::Write<T>(const std::string&, const T*, const Shape&, const DatasetOptions&);  \
  template void H5File::WriteScalar<T>(const std::string&, T);                                        \
  template std::vector<T> H5File::Read<T>(const std::string&, Shape*) const;                          \
  template T H5File::ReadScalar<T>(const std::string&) const;                                         \
  template std::vector<T> H5File::ReadRows<T>(const std::string&, uint64_t, uint64_t) const;          \
  template void H5File::CreateAppendable<T>(const std::string&, const Shape&, const DatasetOptions&); \
  template void H5File::Append<T>(const std::string&, const T*, uint64_t);

NGDF_H5_INSTANTIATE(double)
NGDF_H5_INSTANTIATE(float)
NGDF_H5_INSTANTIATE(int8_t)
NGDF_H5_INSTANTIATE(uint8_t)
NGDF_H5_INSTANTIATE(int32_t)
NGDF_H5_INSTANTIATE(int64_t)

}  // namespace ngdf
