// `ngdf eval-encoder ENCODER --objects-root DIR`: a pretrained shape encoder judged on any folder
// of objects in the ACRONYM layout (grasps/<Cat>_<id>_<scale>.h5 and the meshes they name) or of
// bare meshes (--mesh-pattern, e.g. the YCB layout */textured.obj).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace ngdf {

struct EncoderEvalArguments {
  std::string encoder;                   // an encoder file (pretrain/encoder.h5 or a checkpoint)
  std::string objects_root;              // --objects-root: the ACRONYM-layout folder
  std::vector<std::string> categories;   // --categories: empty = every category found
  int64_t clouds = 8;                    // --clouds: rendered clouds per object
  int64_t points = 20000;                // --points: labelled occupancy points per object
  std::string camera_rig = "uniform";    // --camera-rig: the views (uniform: from every side)
  int64_t views = 4;                     // --views: cameras per cloud, the first of the rig's four yaws
  std::string canonical_turn = "none";   // --canonical-turn: the ingest's turn about z (the frame head's x)
  std::string mesh_pattern;              // --mesh-pattern: a folder of meshes (this glob) instead of ACRONYM's
  std::string workdir = "eval_encoder";  // --workdir: the workspace of the renders and labels
  std::string out;                       // --out: a CSV of the per-object rows
  int threads = 0;
  int64_t seed = 0;
};

// Renders and labels the objects (a resumable pipeline in `workdir`, its recipe written beside it
// as <workdir>.yaml), evaluates the encoder, prints the per-category table; returns the exit code.
int RunEvalEncoder(const EncoderEvalArguments& args);

}  // namespace ngdf
