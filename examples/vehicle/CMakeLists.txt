# A vehicle localizing one radar scan against a route, built against an installed
# radarplace client (not against the radarplace source tree):
#
#   cmake --install build --component client --prefix /opt/radarplace
#   cmake -S examples/vehicle -B build-vehicle -DCMAKE_PREFIX_PATH=/opt/radarplace
#   cmake --build build-vehicle
#   build-vehicle/radarplace-vehicle --target 127.0.0.1:50051 --route city-loop --foray DIR
cmake_minimum_required(VERSION 3.25)
project(radarplace_vehicle LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(radarplace_client 0.1 REQUIRED)

add_executable(radarplace-vehicle vehicle.cc)
target_link_libraries(radarplace-vehicle PRIVATE radarplace::client)
