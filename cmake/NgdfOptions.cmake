# Compiler flags shared by every target: warnings, native arch, sanitizers.
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(NGDF_WERROR)
  add_compile_options(-Werror)
endif()

if(NGDF_NATIVE_ARCH)
  # GCC 12 reports false (maybe-)uninitialized warnings inside its own AVX-512 intrinsics (Eigen).
  add_compile_options(-march=native -Wno-maybe-uninitialized -Wno-uninitialized)
endif()

if(NGDF_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(NGDF_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_compile_definitions(NGDF_NO_TARGET_CLONES)
  add_link_options(-fsanitize=thread)
elseif(NOT NGDF_SANITIZE STREQUAL "")
  message(FATAL_ERROR "NGDF_SANITIZE must be empty, 'address' or 'thread', not '${NGDF_SANITIZE}'")
endif()

# libFuzzer targets (tests/fuzz): every library gets coverage instrumentation and ASan + UBSan;
# only the *_fuzz executables link libFuzzer's main. Needs clang (scripts/fuzz.sh configures it).
if(NGDF_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "NGDF_BUILD_FUZZERS needs clang (-DCMAKE_CXX_COMPILER=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
