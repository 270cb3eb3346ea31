// Stage "ingest": brings objects into the workspace in one format (schema ngdf.object): the mesh
// in metres in the object frame (origin at the area-weighted surface centroid, mesh axes), the
// grasps in that frame (ACRONYM convention), FleX labels, mass, friction, scale.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "pipeline/stage.h"

namespace ngdf {

// Where objects come from.
enum class ObjectSource { kAcronym, kMeshes, kProcedural };
template <>
struct EnumTable<ObjectSource> {
  static constexpr std::pair<ObjectSource, const char*> kNames[] = {{ObjectSource::kAcronym, "acronym"},
                                                                    {ObjectSource::kMeshes, "meshes"},
                                                                    {ObjectSource::kProcedural, "procedural"}};
};
// How a bare mesh's object id is chosen.
enum class MeshId { kStem, kFolder };
template <>
struct EnumTable<MeshId> {
  static constexpr std::pair<MeshId, const char*> kNames[] = {{MeshId::kStem, "stem"}, {MeshId::kFolder, "folder"}};
};

// How the object frame is turned about the mesh's z axis.
enum class CanonicalTurn {
  kNone,            // the mesh's own axes
  kFarthestAlongX,  // the surface's farthest point from its vertical axis along +x (a mug's handle)
};
template <>
struct EnumTable<CanonicalTurn> {
  static constexpr std::pair<CanonicalTurn, const char*> kNames[] = {
      {CanonicalTurn::kNone, "none"}, {CanonicalTurn::kFarthestAlongX, "farthest_along_x"}};
};

// The turn about z (radians) that puts the farthest part of `mesh` (in its object frame) from its
// vertical axis on +x. On 20,000 area-uniform surface samples: the axis passes through the
// medians of their x and y (a handle moves a median less than a mean); the direction is the mean
// direction of the samples within 10% of the largest distance from it.
double FarthestAlongXTurn(const TriangleMesh& mesh);

// The recipe's `objects:` section.
struct ObjectSourceOptions {
  ObjectSource source = ObjectSource::kAcronym;
  PathOption root;                        // acronym: folder with grasps/ and meshes/; meshes: a folder
  std::vector<std::string> categories;    // acronym: e.g. [Bottle, Mug]; empty = all
  std::vector<std::string> include{"*"};  // globs on the object id
  std::vector<std::string> exclude;       // globs on the object id
  int limit = 0;                          // take at most this many (after sorting); 0 = all
  std::string pattern = "*.obj";          // meshes: glob on the path below root
  double scale = 1.0;                     // meshes: file units -> metres
  MeshId id_from = MeshId::kStem;         // meshes: the file name or its parent folder
  PathOption mass_file;                   // meshes: JSON {id: kg}; optional
  std::vector<std::string> kinds{"mug", "bottle", "bowl"};  // procedural
  int count = 1;                                            // procedural: objects per kind
  int segments = 48;                                        // procedural: resolution around the axis

  template <class V>
  void Visit(V& v) {
    v("source", source, "where objects come from: acronym, meshes or procedural");
    v("root", root, "acronym: folder holding grasps/ and meshes/; meshes: folder of mesh files");
    v("categories", categories, "acronym: categories to take, e.g. [Bottle, Mug]; empty = all");
    v("include", include, "globs on the object id that select objects");
    v("exclude", exclude, "globs on the object id that drop objects");
    v("limit", limit, "at most this many objects after sorting by id; 0 = all");
    v("pattern", pattern, "meshes: glob on the mesh path relative to root (e.g. */textured.obj)");
    v("scale", scale, "meshes: multiply coordinates by this to get metres");
    v("id_from", id_from, "meshes: object id from the file 'stem' or its parent 'folder'");
    v("mass_file", mass_file, "meshes: JSON file mapping object id to mass in kg");
    v("kinds", kinds, "procedural: shapes to generate (mug, bottle, bowl)");
    v("count", count, "procedural: objects per kind");
    v("segments", segments, "procedural: facets around the axis");
  }
  std::string Check() const;
};

struct IngestOptions {
  bool require_watertight = false;    // fail objects whose mesh is not watertight
  double rigid_tolerance = 1e-4;      // max |R^T R - I| of a grasp rotation
  int max_grasps = 0;                 // keep the first N grasps of each object; 0 = all
  double default_friction = 1.0;      // when the source gives none
  double density_kg_m3 = 150.0;       // mass = density x volume when the source gives none (ACRONYM's density)
  double max_object_size_m = 2.0;     // bounding-box diagonal; larger objects are refused (a wrong scale)
  double max_grasp_distance_m = 1.0;  // hand base farther than this from the object's bounding box: refused
  CanonicalTurn canonical_turn = CanonicalTurn::kNone;  // the object frame's turn about z

  template <class V>
  void Visit(V& v) {
    v("require_watertight", require_watertight, "fail objects whose mesh is not watertight");
    v("rigid_tolerance", rigid_tolerance, "largest |R^T R - I| accepted in a grasp rotation");
    v("max_grasps", max_grasps, "keep only the first N grasps of each object; 0 = all");
    v("default_friction", default_friction, "friction when the source gives none");
    v("density_kg_m3", density_kg_m3, "mass = density x volume for watertight meshes without a mass");
    v("max_object_size_m", max_object_size_m,
      "objects whose bounding-box diagonal exceeds this (m) are refused: the Franka hand grasps centimetre-sized "
      "objects, and a wrong scale would make the later stages' grids and tests explode");
    v("max_grasp_distance_m", max_grasp_distance_m,
      "grasps whose hand base lies farther than this (m) outside the object's bounding box are refused");
    v("canonical_turn", canonical_turn,
      "the object frame's turn about the mesh's z axis: none keeps the mesh's axes; farthest_along_x turns it so the "
      "surface's farthest part from its vertical axis lies along +x, one frame for a category whose meshes face "
      "different ways (a mug's handle)");
  }
  std::string Check() const;
};

class IngestStage : public StageWithOptions<IngestOptions> {
 public:
  IngestStage() : StageWithOptions({"ingest", {}, 1, "meshes and grasps into object files"}) {}

  void Configure(const StageConfig& config) override;
  nlohmann::json ResolvedObjects() const override;
  std::vector<StageItem> ListItems(const StageContext& context) override;
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;

  const ObjectSourceOptions& sources() const { return sources_; }

 protected:
  std::vector<std::string> LateOptions() const override { return {"canonical_turn"}; }  // 0.1.0, 2026-12-17

 private:
  struct SourceItem {
    std::string id;
    std::string path;  // grasp file (acronym) or mesh (meshes); "" for procedural
    std::string kind;  // procedural
    int index = 0;     // procedural
  };
  std::vector<SourceItem> ListSourceItems() const;
  const SourceItem& FindSourceItem(const std::string& id);

  ObjectSourceOptions sources_;
  // Filled by ListItems (which the runner calls before RunItem), read-only while items run.
  std::map<std::string, SourceItem> listed_;
  nlohmann::json masses_;
};

std::unique_ptr<Stage> MakeIngestStage();

}  // namespace ngdf
