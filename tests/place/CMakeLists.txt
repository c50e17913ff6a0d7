radarplace_test(place_test
  SOURCES distances_test.cc route_index_test.cc
  DEPS radarplace_place
  LABELS unit)
