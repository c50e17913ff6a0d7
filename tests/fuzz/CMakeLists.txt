# A short run of every libFuzzer target (scripts/fuzz) on its seed corpus: builds the
# clang fuzz project beside this build and fails on any crash, leak or sanitizer report.
add_test(NAME fuzz_smoke_test
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/fuzz --seconds 10 --jobs 2
                 --build ${PROJECT_BINARY_DIR}/fuzz-build)
set_tests_properties(fuzz_smoke_test PROPERTIES LABELS integration TIMEOUT 900 RUN_SERIAL TRUE)
