# The installable client: `cmake --install build --component client` puts one shared
# library (libradarplace_client: the client, the wire messages, lib/radar and the Scan
# Context of lib/baseline), the
# headers it exposes, radarplace-client, a CMake package (find_package(radarplace_client)
# -> radarplace::client) and radarplace_client.pc under the prefix.
#
# One shared library rather than the four static ones the build uses: a consumer then
# links only what the installed headers use (gRPC, protobuf, Abseil). OpenCV, which
# lib/radar decodes PNGs with, stays a private dependency of the .so, and libtorch and
# FAISS are in no part of it (tests/client/install_test.sh checks both).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The static libraries are compiled position-independent (CMAKE_POSITION_INDEPENDENT_CODE),
# so their objects link straight into the shared one without a second compilation.
add_library(radarplace_client_shared SHARED
  $<TARGET_OBJECTS:radarplace_client> $<TARGET_OBJECTS:radarplace_proto>
  $<TARGET_OBJECTS:radarplace_radar> $<TARGET_OBJECTS:radarplace_baseline>
  $<TARGET_OBJECTS:radarplace_common>)
set_target_properties(radarplace_client_shared PROPERTIES
  OUTPUT_NAME radarplace_client
  EXPORT_NAME client
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
set(installed_include ${CMAKE_INSTALL_INCLUDEDIR}/radarplace)
# Headers keep the paths the sources include them by ("client/...", "lib/radar/...",
# "radarplace/v1/..."): include/radarplace for the first two, include for the third.
target_include_directories(radarplace_client_shared PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/proto>
  $<INSTALL_INTERFACE:${installed_include}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(radarplace_client_shared
  PUBLIC gRPC::grpc++ protobuf::libprotobuf absl::status absl::statusor absl::strings
         absl::str_format
  PRIVATE opencv_core opencv_imgcodecs opencv_imgproc nlohmann_json::nlohmann_json
          Threads::Threads)
add_library(radarplace::client ALIAS radarplace_client_shared)

install(TARGETS radarplace_client_shared EXPORT radarplace_client_targets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT client NAMELINK_COMPONENT client)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/client/ DESTINATION ${installed_include}/client
        COMPONENT client FILES_MATCHING PATTERN "*.h" PATTERN "cli" EXCLUDE
        PATTERN "install" EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/lib/radar/ DESTINATION ${installed_include}/lib/radar
        COMPONENT client FILES_MATCHING PATTERN "*.h")
# The one lib/common header a client header includes (latency percentiles).
install(FILES ${PROJECT_SOURCE_DIR}/lib/common/quantile.h
        DESTINATION ${installed_include}/lib/common COMPONENT client)
install(DIRECTORY ${PROJECT_BINARY_DIR}/proto/radarplace/v1/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/radarplace/v1
        COMPONENT client FILES_MATCHING PATTERN "*.pb.h")
# The .proto files too, so a consumer in another language generates from the same contract.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/proto/radarplace/v1/
        DESTINATION ${CMAKE_INSTALL_DATADIR}/radarplace/proto/radarplace/v1
        COMPONENT client FILES_MATCHING PATTERN "*.proto")

set(package_dir ${CMAKE_INSTALL_LIBDIR}/cmake/radarplace_client)
install(EXPORT radarplace_client_targets NAMESPACE radarplace::
        FILE radarplace_client-targets.cmake DESTINATION ${package_dir} COMPONENT client)
configure_package_config_file(radarplace_client-config.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/radarplace_client-config.cmake INSTALL_DESTINATION ${package_dir})
# 0.x: a minor release may change the API, so only the same minor version matches.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/radarplace_client-config-version.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/radarplace_client-config.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/radarplace_client-config-version.cmake
        DESTINATION ${package_dir} COMPONENT client)

# pkg-config: paths relative to the .pc file, so --prefix at install time is honoured.
file(RELATIVE_PATH pc_to_prefix /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
configure_file(radarplace_client.pc.in ${CMAKE_CURRENT_BINARY_DIR}/radarplace_client.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/radarplace_client.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT client)
