# A project outside ngdf that uses the installed package: find_package(ngdf), ngdf::planner and
# ngdf::trainer (the probe also writes a shape encoder file).
# It builds tests/tools/field_probe.cc (PROBE_SOURCE) against the installed headers and
# libraries; tests/consumer/run.sh compares its output with the in-tree build's.
cmake_minimum_required(VERSION 3.22)
project(ngdf_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(ngdf 0.3 REQUIRED)
add_executable(consumer ${PROBE_SOURCE})
target_link_libraries(consumer PRIVATE ngdf::planner ngdf::trainer)
