// Fuzz targets for every HDF5 schema reader ngdf has (the ngdf.* schemas, the planner's SDF
// grid and the ACRONYM grasp file); byte 0 of the input chooses the reader. Two targets are built from this file:
//   hdf5:     the rest of the input is a program of datasets and attributes (names from the
//             schemas, any shape, type and value, NaN and infinity included, shapes declared far
//             larger than what is stored) that libhdf5 writes into a well-formed file: this
//             exercises the readers' own checks, and must never crash.
//   hdf5_raw: the rest of the input is the file's bytes (seeds: one real file per schema), so
//             mutations are bit flips inside real files and reach libhdf5's parser first. Debian
//             12's libhdf5 1.10.8 has memory-safety bugs on crafted files (found here: an
//             out-of-bounds and an overlapping memcpy in H5HG_read, a use-after-free in a
//             memcpy, reads that never end); ngdf cannot fix those, so each input is read as a
//             file from outside the workspace is (ReadUntrustedHdf5): the same reader first in
//             a forked child, whose crash or hang is the file's InputError. What this target
//             looks for is a crash here after the child's read passed: a gap in that containment.
//             (A bug of ngdf's own reader would also be contained here; the hdf5 target, which
//             never forks, is the one that finds those.)
#include <hdf5.h>

#include <algorithm>
#include <string>
#include <vector>

#include "field/model_file.h"
#include "geometry/sdf_grid.h"
#include "io/acronym_file.h"
#include "io/clouds_file.h"
#include "io/grasps_file.h"
#include "io/hdf5_file.h"
#include "io/labels_file.h"
#include "io/latents_file.h"
#include "io/object_file.h"
#include "io/occupancy_file.h"
#include "io/queries_file.h"
#include "io/sdf_file.h"
#include "tests/fuzz/fuzz_util.h"
#include "trainer/checkpoint.h"
#include "trainer/pretrain_checkpoint.h"

namespace {

namespace fs = std::filesystem;
using ngdf::fuzz::ByteReader;

void ReadWith(int reader, const fs::path& path) {
  switch (reader) {
    case 0:
      (void)ngdf::ReadGraspsFile(path);
      break;
    case 1:
      (void)ngdf::ReadValidGraspsFile(path);
      break;
    case 2:
      (void)ngdf::ReadCloudsFile(path);
      break;
    case 3:
      (void)ngdf::ReadOccupancyFile(path);
      break;
    case 4:
      (void)ngdf::ReadLatentsFile(path);
      break;
    case 5:
      (void)ngdf::ReadLabelsFile(path);
      break;
    case 6:
      (void)ngdf::ReadQueriesFile(path);
      break;
    case 7:
      (void)ngdf::ReadObjectFile(path);
      break;
    case 8:
      (void)ngdf::ReadModelFile(path);
      break;
    case 9:
      (void)ngdf::ReadCheckpoint(path);
      break;
    case 10:
      (void)ngdf::ReadEncoderFile(path);
      break;
    case 11:
      (void)ngdf::ReadAcronymGrasps(path, 0, 1e-4);
      break;
    default:
      (void)ngdf::ReadSdfFile(path);
      break;
  }
}
constexpr int kReaders = 13;

const char* const kNames[] = {"grasps/transforms",
                              "grasps/qualities/flex/object_in_gripper",
                              "object/file",
                              "object/scale",
                              "object/mass",
                              "object/friction",
                              "object/mesh_from_object",
                              "mesh/vertices",
                              "mesh/faces",
                              "mesh/area",
                              "mesh/volume",
                              "mesh/bbox_min",
                              "mesh/bbox_max",
                              "grasps/object_from_grasp",
                              "grasps/contacts",
                              "grasps/source_labels",
                              "valid/object_from_grasp",
                              "valid/contacts",
                              "valid/normals",
                              "valid/cosine",
                              "valid/grasp_index",
                              "clouds/points",
                              "clouds/offsets",
                              "clouds/world_from_object",
                              "clouds/cloud_mean",
                              "clouds/camera_index",
                              "clouds/attempts",
                              "clouds/full_points",
                              "clouds/full_offsets",
                              "clouds/merged_points",
                              "cameras/intrinsics",
                              "cameras/world_from_camera",
                              "cameras/size",
                              "cameras/near_far",
                              "occupancy/points",
                              "occupancy/inside",
                              "occupancy/winding_number",
                              "latents",
                              "labels/success",
                              "labels/phase",
                              "labels/slip_m",
                              "labels/opening_m",
                              "labels/done",
                              "labels/source_labels",
                              "queries/positions",
                              "queries/quaternions",
                              "queries/distances",
                              "queries/nearest",
                              "queries/is_positive",
                              "queries/validation",
                              "queries/flipped",
                              "positives/object_from_grasp",
                              "positives/source_index",
                              "histogram/counts",
                              "histogram/edges",
                              "model/lin0.weight",
                              "model/lin0.bias",
                              "config/model/input_dim",
                              "config/model/hidden_width",
                              "config/model/hidden_layers",
                              "config/model/output_dim",
                              "config/model/weight_norm_layers",
                              "config/model/output_activation",
                              "config/objects",
                              "config/sampler/frame",
                              "config/sampler/latent",
                              "config/sampler/latent_dim",
                              "config/sampler/cloud_axes",
                              "optimizer/pending_loss_sum",
                              "optimizer/pending_loss_count",
                              "history/step",
                              "history/epoch",
                              "history/train_loss",
                              "history/validation_loss",
                              "config/encoder/neighbours",
                              "config/encoder/hidden",
                              "config/encoder/latent_channels",
                              "config/encoder/blocks",
                              "config/encoder/input_scale",
                              "config/decoder/width",
                              "config/decoder/blocks",
                              "split/train_objects",
                              "split/held_out_objects",
                              "training/objects",
                              "sampler/axis_readout",
                              "min_corner",
                              "delta",
                              "cells",
                              "values",
                              "decoder/config/weight_norm_layers",
                              "training/history/step"};
const char* const kAttributes[] = {"schema",        "schema_version", "object_id", "stamp",         "step",
                                   "total_steps",   "batch_size",     "seed",      "fingerprint",   "count",
                                   "latent_dim",    "tip_offset_m",   "radius_m",  "trained_steps", "symmetric",
                                   "encoder_stamp", "category",       "near_rows", "positives",     "source"};
const char* const kSchemas[] = {"ngdf.grasps",  "ngdf.valid_grasps", "ngdf.clouds",  "ngdf.occupancy",
                                "ngdf.latents", "ngdf.labels",       "ngdf.queries", "ngdf.object",
                                "ngdf.model",   "ngdf.checkpoint",   "ngdf.encoder", "",
                                "ngdf.sdf"};

std::string PickName(ByteReader& in) {
  const uint8_t b = in.Byte();
  constexpr size_t n = sizeof(kNames) / sizeof(kNames[0]);
  return b < 2 * n ? kNames[b % n] : "x/" + std::to_string(b);
}

hid_t PickType(uint8_t b) {
  static const hid_t* kTypes[] = {&H5T_NATIVE_DOUBLE, &H5T_NATIVE_FLOAT, &H5T_NATIVE_INT64,
                                  &H5T_NATIVE_INT32,  &H5T_NATIVE_INT8,  &H5T_NATIVE_UINT8};
  return *kTypes[b % 6];
}

hid_t StringType() {
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  return type;
}

void AddNumeric(hid_t file, ByteReader& in, bool huge) {
  const std::string name = PickName(in);
  const hid_t type = PickType(in.Byte());
  const int rank = in.Byte() % 4;
  hsize_t dims[3] = {0, 0, 0}, chunk[3] = {1, 1, 1};
  hsize_t count = 1;
  for (int d = 0; d < rank; ++d) {
    dims[d] = huge ? hsize_t(in.Raw<uint32_t>()) + 1 : in.Byte() % 9;
    count *= dims[d];
  }
  const hid_t space = H5Screate_simple(rank, dims, nullptr);
  const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (huge && rank > 0) H5Pset_chunk(dcpl, rank, chunk);
  const hid_t dataset = H5Dcreate2(file, name.c_str(), type, space, lcpl, dcpl, H5P_DEFAULT);
  if (dataset >= 0 && !huge && count > 0) {
    std::vector<double> values(count);
    const uint8_t pattern = in.Byte();
    for (auto& v : values) v = pattern & 1 ? in.Raw<double>() : double(int8_t(in.Byte()));
    H5Dwrite(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
  }
  if (dataset >= 0) H5Dclose(dataset);
  H5Pclose(dcpl);
  H5Pclose(lcpl);
  H5Sclose(space);
}

void AddString(hid_t file, ByteReader& in) {
  const std::string name = PickName(in);
  std::string value;
  for (int n = in.Byte() % 24; n > 0; --n) value += char(in.Byte());
  const hid_t type = StringType(), space = H5Screate(H5S_SCALAR), lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  const hid_t dataset = H5Dcreate2(file, name.c_str(), type, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
  if (dataset >= 0) {
    const char* text = value.c_str();
    H5Dwrite(dataset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, &text);
    H5Dclose(dataset);
  }
  H5Pclose(lcpl);
  H5Sclose(space);
  H5Tclose(type);
}

void AddAttribute(hid_t file, ByteReader& in, int reader) {
  const uint8_t which = in.Byte();
  const std::string key = kAttributes[which % (sizeof(kAttributes) / sizeof(kAttributes[0]))];
  // Mostly a scalar; with bit 6 of `which` an array of 0-3 values where readers take one.
  const hsize_t count = which & 0x40 ? hsize_t(in.Byte() % 4) : 1;
  const hid_t space = which & 0x40 ? H5Screate_simple(1, &count, nullptr) : H5Screate(H5S_SCALAR);
  const uint8_t kind = in.Byte() % 4;
  if (kind == 0 || kind == 3) {  // a string: the schema name (kind 3) or fuzz bytes
    std::string value = kind == 3 ? kSchemas[reader] : "";
    for (int n = kind == 3 ? 0 : in.Byte() % 16; n > 0; --n) value += char(in.Byte());
    const hid_t type = StringType();
    const hid_t attribute = H5Acreate2(file, key.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
    const std::vector<const char*> text(std::max<hsize_t>(count, 1), value.c_str());
    if (attribute >= 0) H5Awrite(attribute, type, text.data()), H5Aclose(attribute);
    H5Tclose(type);
  } else {
    const hid_t type = kind == 1 ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
    const int64_t integer = which & 0x80 ? in.Raw<int64_t>() : int64_t(in.Byte() % 4);
    const double real = in.Raw<double>();
    const std::vector<int64_t> integers(std::max<hsize_t>(count, 1), integer);
    const std::vector<double> reals(std::max<hsize_t>(count, 1), real);
    const hid_t attribute = H5Acreate2(file, key.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (attribute >= 0)
      H5Awrite(attribute, type, kind == 1 ? static_cast<const void*>(integers.data()) : reals.data()),
          H5Aclose(attribute);
  }
  H5Sclose(space);
}

bool WriteProgram(const fs::path& path, ByteReader& in, int reader) {
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) return false;
  for (int op = 0; op < 64 && !in.empty(); ++op) {
    switch (in.Byte() % 4) {
      case 0:
        AddNumeric(file, in, false);
        break;
      case 1:
        AddString(file, in);
        break;
      case 2:
        AddAttribute(file, in, reader);
        break;
      default:
        AddNumeric(file, in, true);
        break;
    }
  }
  H5Fclose(file);
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const bool quiet = [] { return H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr) >= 0; }();
  (void)quiet;
  ByteReader in(data, size);
  const int reader = in.Byte() % kReaders;
#ifdef NGDF_FUZZ_HDF5_RAW
  constexpr bool program = false;
#else
  constexpr bool program = true;
#endif
  const fs::path path = ngdf::fuzz::ScratchDir() / "input.h5";
  if (program) {
    if (!WriteProgram(path, in, reader)) return 0;
  } else {
    const std::string bytes = in.Rest();
    ngdf::fuzz::WriteScratch("input.h5", reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  }
  ngdf::fuzz::ExpectOnlyNgdfErrors("hdf5", [&] {
    // Raw bytes are an untrusted file: read in a child first, as ingest, `ngdf inspect` and the
    // model loader read files from outside the workspace. The child's bound (10 s) is below
    // libFuzzer's timeout, so a read that never ends is the file's error too.
    if (program) {
      ReadWith(reader, path);
    } else {
      ngdf::ReadUntrustedHdf5(
          path, [&] { ReadWith(reader, path); }, 10);
    }
  });
  return 0;
}
