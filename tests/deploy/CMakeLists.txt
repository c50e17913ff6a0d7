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

# The dashboard and alerts against the real server's /metrics, and promtool on both.
if(TARGET radarplace-server AND TARGET radarplace-client AND TARGET radarplace)
  add_test(NAME monitoring_test
           COMMAND ${RADARPLACE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/monitoring_test.py
                   ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} $<TARGET_FILE:radarplace-server>
                   $<TARGET_FILE:radarplace-client> $<TARGET_FILE:radarplace-health-probe>)
  set_tests_properties(monitoring_test PROPERTIES LABELS integration TIMEOUT 600
                       ENVIRONMENT "TEST_TMPDIR=${RADARPLACE_TEST_TMPDIR}")
endif()
