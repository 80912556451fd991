# Shared fixtures (tests/common/sf_test.h): random numbers, temporary folders, files, assert_near.
add_library(sf_test_common STATIC common/sf_test.c)
target_include_directories(sf_test_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(sf_test_common PUBLIC PkgConfig::CMOCKA ${MATH_LIBRARY})

# sf_test(NAME SOURCES... LIBS libs... [LABELS labels...]): one cmocka program, one ctest test,
# linked with the shared fixtures.
function(sf_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src
                             ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${T_LIBS} sf_test_common PkgConfig::CMOCKA ${MATH_LIBRARY})
  add_test(NAME ${name} COMMAND ${name})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT})
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
endfunction()

foreach(area engine analysis silo measure io figures config run cli study paper)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
