// The shape encoder judged on objects of one's own: for rendered clouds of each object, the
// occupancy its decoder predicts (IoU at logit 0 and at the best threshold), the latent's
// eigenvalue fractions and lean toward world z, and its equivariance (the latent of a turned cloud
// against the turned latent), per object and pooled per category. `ngdf eval-encoder` renders the
// clouds and labels the points with the pipeline, then calls EvaluateEncoder.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "trainer/pretrain.h"
#include "trainer/pretrain_checkpoint.h"

namespace ngdf {

struct EncoderEvaluationRow {
  std::string name;      // the object id, or the category for a pooled row
  std::string category;  // the id up to its first '_'
  std::string split;     // train, held_out (of the encoder file's split) or unseen; "" for a category
  OccupancyScore score;
  double equivariance_error = 0;  // max over the clouds of |E(R P) - R E(P)| / |E(P)|, R seeded
  int64_t objects = 0;
};

struct EncoderEvaluation {
  std::vector<EncoderEvaluationRow> objects;     // one per object, in the order given
  std::vector<EncoderEvaluationRow> categories;  // pooled, sorted by category
  std::string Table() const;                     // markdown, one row per category
  std::string ObjectsCsv() const;                // one row per object
};

// Every cloud of every object (`max_points` labelled points a cloud; 0 = all), on `threads`.
EncoderEvaluation EvaluateEncoder(const EncoderFile& encoder, const std::vector<PretrainObject>& objects,
                                  int64_t max_points, uint64_t seed, int threads);

}  // namespace ngdf
