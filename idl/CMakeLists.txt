# Protobuf schemas (experiment files, results, model checkpoints): code generated into the
# build folder at build time, one library the rest links to.
set(UPDRAFT_PROTOS experiment.proto model.proto results.proto)
add_library(updraft_proto STATIC ${UPDRAFT_PROTOS})
protobuf_generate(TARGET updraft_proto LANGUAGE cpp
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(updraft_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(updraft_proto PUBLIC protobuf::libprotobuf)
# Generated code is not ours to warn about.
target_compile_options(updraft_proto PRIVATE -w)
