// ngdf.read(path): any HDF5 file ngdf reads (every ngdf.* schema, ACRONYM grasp files, models)
// as {"schema", "datasets", "attributes", "skipped"}: every dataset as a numpy array in its stored
// type, every attribute as a Python value, keyed by their paths; a file from outside the workspace
// read first in a forked child (ReadUntrustedHdf5).
#pragma once

#include <pybind11/pybind11.h>

#include <string>

namespace ngdf {

pybind11::dict ReadHdf5(const std::string& path_text);

}  // namespace ngdf
