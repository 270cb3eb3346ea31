// The one lock around every libhdf5 call (io/hdf5_file.cc, io/hdf5_probe.cc): HDF5's C++ layer
// is not thread-safe even where the C library is built thread-safe. Private to io/.
#pragma once

#include <mutex>

namespace ngdf {

std::recursive_mutex& Hdf5LibraryMutex();

}  // namespace ngdf
