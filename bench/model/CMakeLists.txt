# Model benchmarks: architecture check against torchvision; MC-dropout family cost and
# the cost of a query scan's search views; a composite model beside its finest member.
foreach(bench architecture_check family_bench composite_bench)
  add_executable(${bench} ${bench}.cc)
  target_link_libraries(${bench} PRIVATE radarplace_model radarplace_radar radarplace_common)
  target_compile_definitions(${bench} PRIVATE RADARPLACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
