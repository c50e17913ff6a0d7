# The client library: unit pieces and a scripted fake server (client_test), the
# real in-process server and three-shard sharding (client_server_test).
radarplace_test(client_test
  SOURCES shard_map_test.cc summaries_test.cc client_fake_server_test.cc fake_map_service.cc
  DEPS radarplace_client
  LABELS unit)

radarplace_test(client_server_test
  SOURCES client_server_test.cc sharding_test.cc server_fixture.cc tiny_foray.cc
          fake_map_service.cc
  DEPS radarplace_client radarplace_server_lib radarplace_server_testing
  LABELS integration)

radarplace_test(client_cli_test
  SOURCES cli_test.cc server_fixture.cc tiny_foray.cc fake_map_service.cc
  DEPS radarplace_client radarplace_server_lib radarplace_server_testing
       nlohmann_json::nlohmann_json
  LABELS integration)
if(TARGET client_cli_test)
  add_dependencies(client_cli_test radarplace-client)
endif()

# scripts/demo at the tiny preset, twice (the second run must reuse the first's work).
add_test(NAME client_demo_tiny
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo_test.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/demo_tiny)
set_tests_properties(client_demo_tiny PROPERTIES LABELS "integration;demo" TIMEOUT 600)

# The deployment checks live in tests/deploy; tests/CMakeLists.txt lists the lib,
# server and client modules, so add it from here unless that list names it.
file(READ ${PROJECT_SOURCE_DIR}/tests/CMakeLists.txt radarplace_tests_list)
if(NOT radarplace_tests_list MATCHES "deploy")
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/deploy ${PROJECT_BINARY_DIR}/tests/deploy)
endif()

# The client binaries link neither libtorch nor FAISS.
if(TARGET radarplace-client AND TARGET radarplace-health-probe)
  add_test(NAME client_link_check
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/link_check.sh
                   $<TARGET_FILE:radarplace-client> $<TARGET_FILE:radarplace-health-probe>)
  set_tests_properties(client_link_check PROPERTIES LABELS unit)
endif()

# `cmake --install --component client` into a scratch prefix; examples/vehicle built
# against it localizes a scan against a real radarplace-server (tiny fixture model).
if(TARGET radarplace_client_shared AND TARGET radarplace-server AND TARGET radarplace)
  add_test(NAME client_install_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install_test)
  set_tests_properties(client_install_test PROPERTIES LABELS integration TIMEOUT 900)
endif()
