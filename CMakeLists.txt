cmake_minimum_required(VERSION 3.25)
project(radarplace VERSION 0.1.0 LANGUAGES C CXX)

# One static library per lib/ module; only lib/model and lib/train see libtorch,
# only lib/place sees FAISS, only server/ and client/ see gRPC.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(RADARPLACE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(RADARPLACE_BUILD_BENCH "Build the benchmarks" ON)

# --- dependencies (Debian 12 packages; see scripts/install-deps) ---
find_package(Threads REQUIRED)
find_package(absl REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenMP REQUIRED)          # must precede faiss
find_package(faiss REQUIRED)
find_package(BLAS REQUIRED)
find_package(Torch REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)
if(RADARPLACE_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
endif()
if(RADARPLACE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# Scratch space for tests (see radarplace_test).
set(RADARPLACE_TEST_TMPDIR ${PROJECT_BINARY_DIR}/test-tmp)
file(MAKE_DIRECTORY ${RADARPLACE_TEST_TMPDIR})

# Warnings for our own code only.
set(RADARPLACE_WARNINGS -Wall -Wextra -Wno-unused-parameter)

# radarplace_library(NAME SOURCES... DEPS ...) — a static library rooted at the repo
# so includes read "lib/radar/polar_scan.h".
function(radarplace_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  target_compile_options(${name} PRIVATE ${RADARPLACE_WARNINGS})
  target_link_libraries(${name} ${ARG_DEPS})
endfunction()

# radarplace_test(NAME SOURCES... DEPS ... [NO_DISCOVER]) — one GoogleTest executable whose
# tests CTest discovers; NO_DISCOVER for suites that a wrapper script runs with their fixtures.
function(radarplace_test name)
  if(NOT RADARPLACE_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "NO_DISCOVER" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${RADARPLACE_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    RADARPLACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RADARPLACE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(NOT ARG_NO_DISCOVER)
    # testing::TempDir() points into the build tree, so test data goes away with it.
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS "${ARG_LABELS}"
                         ENVIRONMENT "TEST_TMPDIR=${RADARPLACE_TEST_TMPDIR}")
  endif()
endfunction()

add_subdirectory(lib)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(cli)
if(RADARPLACE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(RADARPLACE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
