// ngdf.read (python/read_file.h).
#include "python/read_file.h"

#include <pybind11/numpy.h>

#include <algorithm>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/hdf5_file.h"

namespace py = pybind11;

namespace ngdf {
namespace {

// ngdf.read: every dataset of an HDF5 file as a numpy array in its stored type (integers and
// floats; scalar strings as str), every attribute as a Python value, keyed by their paths.
template <typename T>
py::array DatasetArray(const H5File& file, const std::string& name) {
  Shape shape;
  const std::vector<T> values = file.Read<T>(name, &shape);
  py::array_t<T> out(std::vector<py::ssize_t>(shape.begin(), shape.end()));
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

py::object DatasetValue(const H5File& file, const std::string& name) {
  using Class = ElementType::Class;
  const ElementType type = file.DatasetType(name);
  if (type.type_class == Class::kString)
    return file.DatasetShape(name).empty() ? py::object(py::str(file.ReadString(name))) : py::object(py::none());
  if (type.type_class == Class::kFloat)
    return type.bytes <= 4 ? DatasetArray<float>(file, name) : DatasetArray<double>(file, name);
  if (type.type_class == Class::kUnsignedInteger && type.bytes == 1) return DatasetArray<uint8_t>(file, name);
  if (type.type_class == Class::kSignedInteger && type.bytes == 1) return DatasetArray<int8_t>(file, name);
  if (type.type_class == Class::kSignedInteger && type.bytes <= 4) return DatasetArray<int32_t>(file, name);
  if (type.type_class == Class::kSignedInteger || type.type_class == Class::kUnsignedInteger)
    return DatasetArray<int64_t>(file, name);
  return py::none();  // compound, enum, opaque, ...: named in "skipped"
}

py::object AttributeValue(const H5File& file, const std::string& object, const std::string& key) {
  using Class = ElementType::Class;
  const ElementType type = file.AttributeType(object, key);
  if (type.type_class == Class::kString) return py::str(file.GetStringAttribute(object, key));
  if (type.type_class == Class::kFloat) return py::float_(file.GetDoubleAttribute(object, key));
  if (type.type_class == Class::kSignedInteger || type.type_class == Class::kUnsignedInteger)
    return py::int_(file.GetIntAttribute(object, key));
  return py::none();
}

void ReadGroup(const H5File& file, const std::string& group, py::dict& datasets, py::dict& attributes,
               py::list& skipped) {
  auto read_attributes = [&](const std::string& object) {
    py::dict values;
    for (const std::string& key : file.AttributeNames(object)) {
      py::object value = py::none();
      try {
        value = AttributeValue(file, object, key);
      } catch (const InputError&) {  // an array attribute
      }
      if (value.is_none())
        skipped.append(object + "@" + key);  // or a type ngdf does not write
      else
        values[py::str(key)] = value;
    }
    if (!values.empty()) attributes[py::str(object)] = values;
  };
  if (group == "/") read_attributes("/");
  for (const std::string& name : file.List(group)) {
    const std::string child = group == "/" ? name : group + "/" + name;
    read_attributes(child);
    if (!file.IsDataset(child)) {
      ReadGroup(file, child, datasets, attributes, skipped);
      continue;
    }
    py::object value = DatasetValue(file, child);
    if (value.is_none())
      skipped.append(child);
    else
      datasets[py::str(child)] = value;
  }
}

}  // namespace

py::dict ReadHdf5(const std::string& path_text) {
  const std::filesystem::path path(path_text);
  NGDF_CHECK_INPUT(std::filesystem::is_regular_file(path), path_text << ": no such file");
  // A file the user names: read first in a child, so a crash inside libhdf5 is a ValueError.
  return ReadUntrustedHdf5(path, [&] {
    const H5File file(path, H5File::Mode::kRead);
    py::dict datasets, attributes;
    py::list skipped;
    ReadGroup(file, "/", datasets, attributes, skipped);
    py::dict out;
    py::dict root = attributes.contains("/") ? py::dict(attributes["/"]) : py::dict();
    out["schema"] = root.contains("schema") ? root["schema"] : py::str("");
    out["datasets"] = datasets;
    out["attributes"] = attributes;
    out["skipped"] = skipped;
    return out;
  });
}

}  // namespace ngdf
