# sf_base: status codes and the version. The revision header is regenerated on every build
# (cmake/revision.cmake rewrites it only when `git describe` changed).
set(SF_REVISION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/revision.h)
add_custom_target(sf_revision
  COMMAND ${CMAKE_COMMAND} -DOUT=${SF_REVISION_HEADER} -DSRC=${PROJECT_SOURCE_DIR}
          -P ${PROJECT_SOURCE_DIR}/cmake/revision.cmake
  BYPRODUCTS ${SF_REVISION_HEADER}
  COMMENT "Recording the source revision")
add_library(sf_base STATIC status.c)
add_dependencies(sf_base sf_revision)
target_include_directories(sf_base PUBLIC ${PROJECT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_compile_definitions(sf_base PRIVATE SILOFLOW_VERSION="${PROJECT_VERSION}")
