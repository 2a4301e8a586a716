# Protobuf schemas (experiment files, results, model checkpoints): code generated into the
# build folder at build time, one library the rest links to.
set(UPDRAFT_PROTOS experiment.proto model.proto results.proto state.proto)
add_library(updraft_proto STATIC ${UPDRAFT_PROTOS})
protobuf_generate(TARGET updraft_proto LANGUAGE cpp
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(updraft_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(updraft_proto PUBLIC protobuf::libprotobuf)
# Generated code is not ours to warn about, and protoc's files each define the same statics.
target_compile_options(updraft_proto PRIVATE -w)
set_target_properties(updraft_proto PROPERTIES UNITY_BUILD OFF)

# DDS topic types: fastddsgen generates the types and their PubSubTypes, and (a second run
# with -typeobject) the type objects. The types are taken from the first run: with
# -typeobject every generated constructor re-registers all type objects, which cost the
# services more than their own work per sample; the type objects are registered once, by
# each participant (dds/participant.cpp), for tools that read types dynamically (echo).
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)
set(UPDRAFT_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/dds)
set(UPDRAFT_IDL_SOURCES)
foreach(stem updraft detections sweep)
  list(APPEND UPDRAFT_IDL_SOURCES
    ${UPDRAFT_IDL_OUT}/${stem}.cxx ${UPDRAFT_IDL_OUT}/${stem}PubSubTypes.cxx ${UPDRAFT_IDL_OUT}/${stem}TypeObject.cxx)
  add_custom_command(
    OUTPUT ${UPDRAFT_IDL_OUT}/${stem}.cxx ${UPDRAFT_IDL_OUT}/${stem}.h
           ${UPDRAFT_IDL_OUT}/${stem}PubSubTypes.cxx ${UPDRAFT_IDL_OUT}/${stem}PubSubTypes.h
           ${UPDRAFT_IDL_OUT}/${stem}TypeObject.cxx ${UPDRAFT_IDL_OUT}/${stem}TypeObject.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${UPDRAFT_IDL_OUT}/typeobject
    COMMAND ${FASTDDSGEN} -typeobject -replace -d ${UPDRAFT_IDL_OUT}/typeobject ${CMAKE_CURRENT_SOURCE_DIR}/${stem}.idl
    COMMAND ${CMAKE_COMMAND} -E copy ${UPDRAFT_IDL_OUT}/typeobject/${stem}TypeObject.cxx
            ${UPDRAFT_IDL_OUT}/typeobject/${stem}TypeObject.h ${UPDRAFT_IDL_OUT}
    COMMAND ${FASTDDSGEN} -replace -d ${UPDRAFT_IDL_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/${stem}.idl
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${stem}.idl
    COMMENT "fastddsgen ${stem}.idl"
    VERBATIM)
endforeach()
# The IDL files' text, compiled in: the schema of every topic in MCAP and Foxglove.
foreach(stem updraft detections sweep)
  string(TOUPPER ${stem} upper)
  file(READ ${CMAKE_CURRENT_SOURCE_DIR}/${stem}.idl IDL_${upper})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${stem}.idl)
endforeach()
configure_file(idl_texts.cpp.in ${UPDRAFT_IDL_OUT}/idl_texts.cpp @ONLY)
add_library(updraft_idl STATIC ${UPDRAFT_IDL_SOURCES} ${UPDRAFT_IDL_OUT}/idl_texts.cpp)
target_include_directories(updraft_idl PUBLIC ${UPDRAFT_IDL_OUT} ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(updraft_idl PUBLIC fastrtps fastcdr)
target_compile_options(updraft_idl PRIVATE -w)
# Not batched by the unity build: fastddsgen's files put `using namespace` at global scope.
set_target_properties(updraft_idl PROPERTIES UNITY_BUILD OFF)
# The detections IDL is the contract for other tools: installed with the project.
install(FILES detections.idl DESTINATION share/updraft/idl)
