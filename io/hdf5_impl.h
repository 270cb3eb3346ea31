// What io/hdf5_file.cc and io/hdf5_attributes.cc share: H5File's libhdf5 state, the one lock
// and the macros that turn libhdf5's exceptions into the file's InputError. Private to io/.
#pragma once

#include <H5Cpp.h>

#include <memory>
#include <mutex>
#include <sstream>
#include <string>

#include "core/error.h"
#include "io/hdf5_file.h"
#include "io/hdf5_lock.h"

namespace ngdf {
namespace hdf5_detail {

// An object path with its leading '/' ("" is the root).
inline std::string Normalize(const std::string& name) {
  if (name.empty()) return "/";
  return name[0] == '/' ? name : "/" + name;
}

struct ObjectHolder {
  std::unique_ptr<H5::Group> group;
  std::unique_ptr<H5::DataSet> dataset;
};

}  // namespace hdf5_detail

struct H5File::Impl {
  std::unique_ptr<H5::H5File> file;
  bool open = false;

  // Creates each missing group on the way to `name`'s parent, without timestamps.
  void EnsureParents(const std::string& name) {
    std::string path = hdf5_detail::Normalize(name);
    size_t pos = 1;
    while ((pos = path.find('/', pos)) != std::string::npos) {
      const std::string group = path.substr(0, pos);
      if (!H5Lexists(file->getId(), group.c_str(), H5P_DEFAULT)) {
        const hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
        H5Pset_obj_track_times(gcpl, false);
        const hid_t created = H5Gcreate2(file->getId(), group.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT);
        H5Pclose(gcpl);
        if (created < 0) throw H5::GroupIException("EnsureParents", "cannot create group " + group);
        H5Gclose(created);
      }
      ++pos;
    }
  }

  H5::H5Object* OpenObject(const std::string& object, hdf5_detail::ObjectHolder& holder) {
    const std::string name = hdf5_detail::Normalize(object);
    H5O_info_t info;
    info.type = H5O_TYPE_GROUP;
    if (name != "/") H5Oget_info_by_name(file->getId(), name.c_str(), &info, H5P_DEFAULT);
    if (info.type == H5O_TYPE_DATASET) {
      holder.dataset = std::make_unique<H5::DataSet>(file->openDataSet(name));
      return holder.dataset.get();
    }
    holder.group = std::make_unique<H5::Group>(file->openGroup(name));
    return holder.group.get();
  }
};

#define NGDF_H5_GUARD std::lock_guard<std::recursive_mutex> h5_lock(Hdf5LibraryMutex())
#define NGDF_H5_TRY try {
#define NGDF_H5_CATCH(what)                                                   \
  }                                                                           \
  catch (const H5::Exception& e) {                                            \
    std::ostringstream msg;                                                   \
    msg << path_.string() << ": " << what << " (" << e.getDetailMsg() << ")"; \
    throw InputError(msg.str());                                              \
  }

}  // namespace ngdf
