// Partial point clouds of a mesh as depth cameras see it (NGDF paper IV-C): the object at a random
// orientation, four cameras around it (or the whole rig turned at random), each view's depth
// image with a sensor's errors, back-projected, merged and farthest-point sampled to a fixed size.
// The render stage writes these; previews, benchmarks and the encoder's evaluation make them too.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/depth_render.h"
#include "io/clouds_file.h"
#include "io/object_file.h"

namespace ngdf {

struct RenderOptions {
  int clouds_per_object = 100;
  int points = 1500;
  bool random_rotation = true;                   // false keeps the object's own orientation
  std::vector<double> object_position{0, 0, 0};  // world position of the object frame
  std::vector<double> camera_yaws_deg{45, 135, 225, 315};
  std::vector<double> camera_pitches_deg{-34};  // one value for all cameras, or one per camera
  std::vector<double> camera_distances_m{0.9};  // one value for all cameras, or one per camera
  int width = 640, height = 480;
  double fx = 450, fy = 450, cx = 320, cy = 240;
  double near_m = 0.5, far_m = 6.0;
  double depth_noise_m = 0.0;
  double dropout = 0.0;
  double flying_pixel_m = 0.0;
  double depth_noise_per_m2 = 0.0;
  double grazing_dropout = 0.0;
  double grazing_start_deg = 60.0;
  double depth_quantization_per_m2 = 0.0;
  int max_attempts = 20;  // redraws of a sample with too few points
  bool keep_full_cloud = false;
  std::string camera_rig = "fixed";                  // fixed | uniform (the rig turned at random per sample)
  std::vector<double> object_scale_range{1.0, 1.0};  // per-axis mesh scale factors [lo, hi]
  std::vector<double> views_per_cloud{0, 0};         // [lo, hi] cameras of the rig per sample (whole); [0, 0] = all

  template <class V>
  void Visit(V& v) {
    v("clouds_per_object", clouds_per_object, "partial clouds rendered per object");
    v("points", points, "points per cloud after farthest point sampling");
    v("random_rotation", random_rotation, "uniformly random object orientation; false keeps the mesh's own");
    v("object_position", object_position, "world position of the object's origin [x, y, z] (m)");
    v("camera_yaws_deg", camera_yaws_deg, "one camera per yaw around the object (degrees)");
    v("camera_pitches_deg", camera_pitches_deg, "camera pitch, one value or one per camera (degrees)");
    v("camera_distances_m", camera_distances_m, "camera distance from the object, one value or one per camera");
    v("width", width, "image width (pixels)");
    v("height", height, "image height (pixels)");
    v("fx", fx, "focal length x (pixels)");
    v("fy", fy, "focal length y (pixels)");
    v("cx", cx, "principal point x (pixels)");
    v("cy", cy, "principal point y (pixels)");
    v("near_m", near_m, "near clipping distance (m)");
    v("far_m", far_m, "far clipping distance (m)");
    v("depth_noise_m", depth_noise_m, "sigma of Gaussian depth noise (m); 0 = off");
    v("dropout", dropout, "probability that a valid pixel is lost; 0 = off");
    v("flying_pixel_m", flying_pixel_m, "drop pixels at depth jumps larger than this (m); 0 = off");
    v("depth_noise_per_m2", depth_noise_per_m2,
      "depth noise growing with the square of the depth: sigma = depth_noise_m + this * z^2 (1/m; a Kinect: about "
      "0.0019, Nguyen et al. 2012); 0 = off");
    v("grazing_dropout", grazing_dropout,
      "probability that a pixel seen at 90 deg incidence is lost, rising linearly from grazing_start_deg (a depth "
      "camera's loss on steep surfaces); 0 = off");
    v("grazing_start_deg", grazing_start_deg, "the incidence angle where grazing_dropout starts (deg)");
    v("depth_quantization_per_m2", depth_quantization_per_m2,
      "inverse depth rounded to multiples of this, so depth levels lie about this * z^2 apart (1/m; a stereo or "
      "structured-light camera's disparity steps: subpixel / (fx * baseline), a RealSense D435 about 0.0027); 0 = off");
    v("max_attempts", max_attempts, "draws of a sample before the object fails");
    v("keep_full_cloud", keep_full_cloud, "also store each merged cloud before sampling");
    v("camera_rig", camera_rig,
      "fixed: the cameras where the options put them; uniform: the whole rig turned by a uniformly random "
      "rotation about the object per sample, so views come from every side (below too) and no world direction "
      "marks the unseen side");
    v("object_scale_range", object_scale_range,
      "[lo, hi]: each sample scales the mesh along its own x, y, z by factors drawn uniformly from [lo, hi] "
      "(NDF's anisotropic scale augmentation; for encoder pretraining only: fields refuse scaled clouds)");
    v("views_per_cloud", views_per_cloud,
      "[lo, hi]: each sample sees the object through n cameras of the rig, n drawn uniformly from [lo, hi] and the "
      "cameras at random (so an encoder trains on single views beside merged ones); [0, 0] = every camera");
  }
  std::string Check() const;
  std::vector<CameraModel> Cameras() const;  // before placement: intrinsics and world_from_camera
  SensorEffects Effects() const {
    return {depth_noise_m,   dropout,           flying_pixel_m,           depth_noise_per_m2,
            grazing_dropout, grazing_start_deg, depth_quantization_per_m2};
  }
};

// One sample of an object: draws a rotation (attempt by attempt) until the views see enough
// points. Deterministic in (seed, sample, attempt). Throws InputError after max_attempts.
CloudSample RenderCloudSample(const ObjectRecord& object, const RenderOptions& options,
                              const std::vector<CameraModel>& cameras, uint64_t sample_seed);

// The depth images of one placement of the object (for previews and tests).
std::vector<DepthImage> RenderViews(const TriangleMesh& object_mesh, const Eigen::Isometry3d& world_from_object,
                                    const std::vector<CameraModel>& cameras);

uint64_t SampleSeed(uint64_t recipe_seed, const std::string& object_id, int sample);

// The visibility cue of a set of renders: how far, along world +z, a cloud's mean sits from the
// object's surface centroid (mean over the samples), and on what fraction of them it is above.
// Cameras that look down put it above on most clouds (encoder-notes: 6.3 mm, 94%); a
// world-fixed cue like that is one a rotation-equivariant latent collapses onto.
struct VisibilityCue {
  double mean_up_m = 0;
  double fraction_up = 0;
};
VisibilityCue MeasureVisibilityCue(const CloudsRecord& record);

}  // namespace ngdf
