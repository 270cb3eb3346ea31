// H5File's attributes: scalar strings, integers and doubles written in place of any old value,
// and read back only where the attribute holds exactly one value of its kind.
#include <algorithm>
#include <string>
#include <type_traits>
#include <vector>

#include "io/hdf5_impl.h"

namespace ngdf {

namespace fs = std::filesystem;
using hdf5_detail::Normalize;
using hdf5_detail::ObjectHolder;

namespace {

// An attribute read into one value must hold one: reading an array attribute into a scalar
// would write past it (a crafted file's "tip_offset_m" of ten doubles).
void CheckOneValue(const H5::Attribute& attribute, const fs::path& path, const std::string& key) {
  const hssize_t points = attribute.getSpace().getSimpleExtentNpoints();
  if (points != 1)
    throw InputError(path.string() + ": attribute '" + key + "' holds " + std::to_string(points) +
                     " values, expected one");
}

// The one value of a numeric attribute, as T.
template <typename T>
T ReadOne(H5::Attribute& attribute, const fs::path& path, const std::string& key) {
  static_assert(std::is_same_v<T, double> || std::is_same_v<T, int64_t>);
  CheckOneValue(attribute, path, key);
  T value{};
  attribute.read(std::is_same_v<T, double> ? H5::PredType::NATIVE_DOUBLE : H5::PredType::NATIVE_INT64, &value);
  return value;
}

}  // namespace

// A scalar attribute `key` of `object` written by write(H5::H5Object&) in place of any old one.
template <typename Writer>
void H5File::ReplaceAttribute(const std::string& object, const std::string& key, Writer write) {
  NGDF_H5_GUARD;
  NGDF_H5_TRY
  ObjectHolder holder;
  H5::H5Object* target = impl_->OpenObject(object, holder);
  if (target->attrExists(key)) target->removeAttr(key);
  write(*target);
  NGDF_H5_CATCH("cannot write attribute '" << key << "' on '" << object << "'")
}

void H5File::SetAttribute(const std::string& object, const std::string& key, const std::string& value) {
  ReplaceAttribute(object, key, [&](H5::H5Object& target) {
    H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
    type.setCset(H5T_CSET_UTF8);
    target.createAttribute(key, type, H5::DataSpace(H5S_SCALAR)).write(type, value);
  });
}

void H5File::SetAttribute(const std::string& object, const std::string& key, int64_t value) {
  ReplaceAttribute(object, key, [&](H5::H5Object& target) {
    target.createAttribute(key, H5::PredType::STD_I64LE, H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_INT64, &value);
  });
}

void H5File::SetAttribute(const std::string& object, const std::string& key, double value) {
  ReplaceAttribute(object, key, [&](H5::H5Object& target) {
    target.createAttribute(key, H5::PredType::IEEE_F64LE, H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_DOUBLE, &value);
  });
}

bool H5File::HasAttribute(const std::string& object, const std::string& key) const {
  NGDF_H5_GUARD;
  if (!Exists(object)) return false;
  NGDF_H5_TRY
  ObjectHolder holder;
  return impl_->OpenObject(object, holder)->attrExists(key);
  NGDF_H5_CATCH("cannot read attributes of '" << object << "'")
}

template <typename Reader>
auto H5File::ReadExistingAttribute(const std::string& object, const std::string& key, Reader read) const {
  NGDF_H5_GUARD;
  if (!HasAttribute(object, key))
    throw InputError(path_.string() + ": attribute '" + key + "' on '" + Normalize(object) + "' is missing");
  NGDF_H5_TRY
  ObjectHolder holder;
  H5::Attribute attribute = impl_->OpenObject(object, holder)->openAttribute(key);
  return read(attribute);
  NGDF_H5_CATCH("cannot read attribute '" << key << "'")
}

std::string H5File::GetStringAttribute(const std::string& object, const std::string& key) const {
  return ReadExistingAttribute(object, key, [&](H5::Attribute& attribute) {
    if (attribute.getTypeClass() != H5T_STRING)
      throw InputError(path_.string() + ": attribute '" + key + "' is not a string");
    CheckOneValue(attribute, path_, key);
    std::string value;
    attribute.read(attribute.getStrType(), value);
    return value;
  });
}

int64_t H5File::GetIntAttribute(const std::string& object, const std::string& key) const {
  return ReadExistingAttribute(object, key,
                               [&](H5::Attribute& attribute) { return ReadOne<int64_t>(attribute, path_, key); });
}

double H5File::GetDoubleAttribute(const std::string& object, const std::string& key) const {
  return ReadExistingAttribute(object, key,
                               [&](H5::Attribute& attribute) { return ReadOne<double>(attribute, path_, key); });
}

std::vector<std::string> H5File::AttributeNames(const std::string& object) const {
  NGDF_H5_GUARD;
  NGDF_H5_TRY
  ObjectHolder holder;
  H5::H5Object* target = impl_->OpenObject(object, holder);
  std::vector<std::string> names;
  const int n = target->getNumAttrs();
  for (int i = 0; i < n; ++i) names.push_back(target->openAttribute(static_cast<unsigned>(i)).getName());
  std::sort(names.begin(), names.end());
  return names;
  NGDF_H5_CATCH("cannot list attributes of '" << object << "'")
}

}  // namespace ngdf
