radarplace_test(place_test
  SOURCES distances_test.cc route_index_test.cc search_structure_test.cc compact_families_test.cc
          save_fault_test.cc
  DEPS radarplace_place
  LABELS unit)
