add_subdirectory(updraft)
foreach(service atmosphere glider worker farm detector)
  add_executable(updraft-${service} ${service}/main.cpp)
  target_link_libraries(updraft-${service} PRIVATE updraft_pipeline)
endforeach()
target_link_libraries(updraft-detector PRIVATE updraft_detection)
install(TARGETS updraft updraft-atmosphere updraft-glider updraft-worker updraft-farm updraft-detector
        RUNTIME DESTINATION bin)
