# Samplers over stage outputs, Adam, the training loop and resumable checkpoints.
ngdf_add_library(ngdf_trainer
  SOURCES
    training_set.cc
    checkpoint.cc
    trainer.cc
    data_parallel.cc
    pretrain.cc
    pretrain_evaluation.cc
    pretrain_checkpoint.cc
    encoder_eval.cc
  PUBLIC_DEPS ngdf_field ngdf_models ngdf_io ngdf_distributed)
