# Benchmarks: each prints what it measured, the thread count and one RESULT line per figure.
# scripts/bench.sh runs them beside the Python peers of shared/bench/peers in the same run.
add_library(ngdf_bench_util STATIC bench_util.cc)
target_include_directories(ngdf_bench_util PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ngdf_bench_util PUBLIC ngdf_rendering ngdf_io ngdf_distributed)
target_compile_definitions(ngdf_bench_util PRIVATE NGDF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(render_bench render_bench.cc)
target_link_libraries(render_bench PRIVATE ngdf_bench_util ngdf_stages)

add_executable(nn_label_bench nn_label_bench.cc)
target_link_libraries(nn_label_bench PRIVATE ngdf_bench_util ngdf_io ngdf_distributed)

add_executable(shake_bench shake_bench.cc)
target_link_libraries(shake_bench PRIVATE ngdf_bench_util ngdf_physics ngdf_stages)

add_executable(train_bench train_bench.cc)
target_link_libraries(train_bench PRIVATE ngdf_bench_util ngdf_trainer ngdf_planner)
add_executable(data_parallel_bench data_parallel_bench.cc)
target_link_libraries(data_parallel_bench PRIVATE ngdf_bench_util ngdf_trainer)

add_executable(gemm_shapes_bench gemm_shapes_bench.cc)
target_link_libraries(gemm_shapes_bench PRIVATE ngdf_bench_util Eigen3::Eigen)
find_library(NGDF_OPENBLAS_LIBRARY openblas)
find_path(NGDF_OPENBLAS_INCLUDE cblas.h PATH_SUFFIXES openblas-pthread openblas)
if(NGDF_OPENBLAS_LIBRARY AND NGDF_OPENBLAS_INCLUDE)
  target_compile_definitions(gemm_shapes_bench PRIVATE NGDF_HAVE_OPENBLAS)
  target_include_directories(gemm_shapes_bench PRIVATE ${NGDF_OPENBLAS_INCLUDE})
  target_link_libraries(gemm_shapes_bench PRIVATE ${NGDF_OPENBLAS_LIBRARY})
endif()

add_executable(encoder_bench encoder_bench.cc)
target_link_libraries(encoder_bench PRIVATE ngdf_models ngdf_io ngdf_distributed)

add_executable(positive_robustness_bench positive_robustness_bench.cc)
target_link_libraries(positive_robustness_bench PRIVATE ngdf_bench_util ngdf_physics)

add_executable(plan_bench plan_bench.cc)
target_link_libraries(plan_bench PRIVATE ngdf_bench_util ngdf_planner ngdf_stages)

add_executable(bf16_gemm_bench bf16_gemm_bench.cc)
target_link_libraries(bf16_gemm_bench PRIVATE ngdf_bench_util ngdf_models)
