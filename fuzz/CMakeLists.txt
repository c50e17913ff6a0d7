# libFuzzer targets for the parsers that take bytes from outside: the Oxford and MulRan
# polar PNG decoders, the wire scan decoder and the route index's on-disk format.
# A project of its own (clang, -fsanitize=fuzzer,address,undefined) over the sources it
# needs, so the fuzz build never pulls in libtorch or gRPC. `make fuzz` builds and runs
# it (scripts/fuzz); seed corpora live in fuzz/corpus/<target>.
cmake_minimum_required(VERSION 3.25)
project(radarplace_fuzz LANGUAGES C CXX)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "fuzz targets need clang (CXX=clang++), got ${CMAKE_CXX_COMPILER_ID}")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

get_filename_component(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
find_package(Threads REQUIRED)
find_package(absl REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(OpenMP REQUIRED)
find_package(faiss REQUIRED)
find_package(BLAS REQUIRED)
find_package(Protobuf REQUIRED)

# Everything is instrumented for coverage and checked by ASan/UBSan; only the targets
# link libFuzzer's main.
set(SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=undefined)
add_compile_options(-fsanitize=fuzzer-no-link ${SANITIZE} -fno-omit-frame-pointer)
add_link_options(${SANITIZE})

set(PROTO_OUT ${PROJECT_BINARY_DIR}/proto)
file(MAKE_DIRECTORY ${PROTO_OUT})
set(PROTO_MESSAGES scan embedding map)  # messages only: no gRPC stubs here
set(PROTO_SOURCES)
foreach(name ${PROTO_MESSAGES})
  add_custom_command(
    OUTPUT ${PROTO_OUT}/radarplace/v1/${name}.pb.cc ${PROTO_OUT}/radarplace/v1/${name}.pb.h
    COMMAND protobuf::protoc --proto_path=${ROOT}/proto --cpp_out=${PROTO_OUT}
            ${ROOT}/proto/radarplace/v1/${name}.proto
    DEPENDS ${ROOT}/proto/radarplace/v1/${name}.proto)
  list(APPEND PROTO_SOURCES ${PROTO_OUT}/radarplace/v1/${name}.pb.cc)
endforeach()

add_library(fuzz_common STATIC ${ROOT}/lib/common/env.cc)
target_include_directories(fuzz_common PUBLIC ${ROOT})
target_link_libraries(fuzz_common PUBLIC absl::status absl::statusor absl::strings)

add_library(fuzz_radar STATIC
  ${ROOT}/lib/radar/polar_scan.cc ${ROOT}/lib/radar/png_file.cc ${ROOT}/lib/radar/oxford_png.cc
  ${ROOT}/lib/radar/mulran_png.cc ${ROOT}/lib/radar/cartesian.cc
  ${ROOT}/lib/radar/cartesian_cache.cc)
target_include_directories(fuzz_radar PUBLIC ${ROOT})
target_link_libraries(fuzz_radar PUBLIC fuzz_common absl::status absl::statusor absl::strings
                      opencv_core opencv_imgcodecs opencv_imgproc Threads::Threads)

add_library(fuzz_place STATIC ${ROOT}/lib/place/route_index.cc ${ROOT}/lib/place/route_index_image.cc
                              ${ROOT}/lib/place/family_bounds.cc
                              ${ROOT}/lib/place/family_projection.cc ${ROOT}/lib/place/search_structure.cc
                              ${ROOT}/lib/place/variance_codec.cc
                              ${ROOT}/lib/place/distances.cc)
target_include_directories(fuzz_place PUBLIC ${ROOT})
target_link_libraries(fuzz_place PUBLIC fuzz_common absl::status absl::statusor absl::strings faiss
                      OpenMP::OpenMP_CXX ${BLAS_LIBRARIES})

add_library(fuzz_scan_decoder STATIC ${ROOT}/server/scan_decoder.cc
                                     ${PROTO_OUT}/radarplace/v1/scan.pb.cc)
target_include_directories(fuzz_scan_decoder PUBLIC ${ROOT} ${PROTO_OUT})
target_link_libraries(fuzz_scan_decoder PUBLIC fuzz_radar protobuf::libprotobuf)

# CURRENT and manifest.json, as the route store's loader parses them.
add_library(fuzz_route_files STATIC ${ROOT}/server/route_files.cc ${ROOT}/server/user_string.cc
                                    ${PROTO_SOURCES})
target_include_directories(fuzz_route_files PUBLIC ${ROOT} ${PROTO_OUT})
target_link_libraries(fuzz_route_files PUBLIC protobuf::libprotobuf absl::status absl::statusor
                      absl::strings)

foreach(target oxford_png mulran_png scan_decoder route_index route_files)
  add_executable(${target}_fuzzer ${target}_fuzzer.cc)
  target_link_options(${target}_fuzzer PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(oxford_png_fuzzer PRIVATE fuzz_radar)
target_link_libraries(mulran_png_fuzzer PRIVATE fuzz_radar)
target_link_libraries(scan_decoder_fuzzer PRIVATE fuzz_scan_decoder)
target_link_libraries(route_index_fuzzer PRIVATE fuzz_place)
target_link_libraries(route_files_fuzzer PRIVATE fuzz_route_files)

# Seed corpus writer (not a fuzzer: its own main).
add_executable(make_seeds make_seeds.cc)
target_link_libraries(make_seeds PRIVATE fuzz_radar fuzz_place fuzz_scan_decoder)
