# Tests mirror the source tree. Labels: unit (no sockets, no processes), integration (real
# processes on loopback), physics (analytic / published references), slow (> 30 s).
foreach(area common wire dem cfd forces coupling analysis integration postprocess)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
