# Deployment files checked without Docker or a cluster (tests/deploy/deploy_test.py).
find_program(RADARPLACE_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(deploy_binaries)
if(TARGET radarplace-server AND TARGET radarplace-health-probe)
  set(deploy_binaries $<TARGET_FILE:radarplace-server> $<TARGET_FILE:radarplace-health-probe>)
endif()
add_test(NAME deploy_test
         COMMAND ${RADARPLACE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/deploy_test.py
                 ${PROJECT_SOURCE_DIR} ${deploy_binaries})
set_tests_properties(deploy_test PROPERTIES LABELS unit TIMEOUT 300)
