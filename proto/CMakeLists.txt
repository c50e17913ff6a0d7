# The wire contract, compiled once into radarplace_proto (messages + gRPC stubs).
set(PROTO_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/radarplace/v1/scan.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/radarplace/v1/embedding.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/radarplace/v1/map.proto)
set(PROTO_OUT ${PROJECT_BINARY_DIR}/proto)
file(MAKE_DIRECTORY ${PROTO_OUT})
set(PROTO_SRCS)
foreach(proto ${PROTO_FILES})
  get_filename_component(stem ${proto} NAME_WE)
  set(base ${PROTO_OUT}/radarplace/v1/${stem})
  list(APPEND PROTO_SRCS ${base}.pb.cc ${base}.grpc.pb.cc)
  add_custom_command(
    OUTPUT ${base}.pb.cc ${base}.pb.h ${base}.grpc.pb.cc ${base}.grpc.pb.h
    COMMAND protobuf::protoc
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --cpp_out=${PROTO_OUT}
      --grpc_out=${PROTO_OUT}
      --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
      ${proto}
    DEPENDS ${PROTO_FILES}
    COMMENT "protoc ${stem}.proto")
endforeach()
add_library(radarplace_proto STATIC ${PROTO_SRCS})
target_include_directories(radarplace_proto PUBLIC ${PROTO_OUT})
target_link_libraries(radarplace_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
