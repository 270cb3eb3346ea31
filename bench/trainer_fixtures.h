// The decoder the training benchmarks time, and the stand-in training set the Trainer's
// constructor needs (the benchmarks step on their own batches).
#pragma once

#include "models/mlp.h"
#include "trainer/training_set.h"

namespace ngdf {

// The peer's network: weight norm on the 8 hidden Linear layers, the output layer plain.
inline MlpConfig PeerArchitecture() {
  MlpConfig config;
  config.weight_norm_layers = {0, 1, 2, 3, 4, 5, 6, 7};
  return config;
}

// A TrainingSet is required by the Trainer's constructor; the benchmark steps bypass it.
inline TrainingSet DummySet(int64_t rows) {
  TrainingObject object;
  QueriesRecord& q = object.queries;
  q.object_id = "bench";
  q.positives = {Eigen::Isometry3d::Identity()};
  for (int64_t r = 0; r < rows; ++r) {
    q.positions.insert(q.positions.end(), {0, 0, 0});
    q.quaternions.insert(q.quaternions.end(), {1, 0, 0, 0});
    q.nearest.push_back(0);
    q.flipped.push_back(0);
    q.distances.insert(q.distances.end(), 6, 0.0f);
    q.is_positive.push_back(0);
    q.validation.push_back(0);
  }
  SamplerOptions options;
  options.latent = LatentSource::kZero;
  return TrainingSet({object}, options, 0);
}

}  // namespace ngdf
