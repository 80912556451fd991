cmake_minimum_required(VERSION 3.20)
project(siloflow VERSION 0.1.0 DESCRIPTION "2D silo discharge simulations of disks and polygons"
        LANGUAGES C)

set(CMAKE_C_STANDARD 17)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SILOFLOW_WERROR "Treat warnings as errors" OFF)
option(SILOFLOW_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SILOFLOW_TSAN "Build with ThreadSanitizer (not together with SILOFLOW_SANITIZE)" OFF)
option(SILOFLOW_PHASE_TIMES "Time the native engine's waits at barriers (sf_step_profile.wait; for benchmarks)" OFF)
option(SILOFLOW_WITH_BOX2D "Build the Box2D 2.4.1 reference engine when libbox2d-dev is present" ON)

# _DEFAULT_SOURCE for M_PI, clock_gettime, mkstemp and friends under strict C17.
add_compile_definitions(_DEFAULT_SOURCE _POSIX_C_SOURCE=200809L)
# Bit-identical results on one binary: no fused multiply-add contraction.
add_compile_options(-Wall -Wextra -Wpedantic -ffp-contract=off)
if(SILOFLOW_WERROR)
  add_compile_options(-Werror)
endif()
option(SILOFLOW_FUZZ "Build the libFuzzer targets in fuzz/ (clang; instruments everything)" OFF)
if(SILOFLOW_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SILOFLOW_FUZZ needs clang: -DCMAKE_C_COMPILER=clang")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SILOFLOW_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SILOFLOW_PHASE_TIMES)
  add_compile_definitions(SILOFLOW_PHASE_TIMES=1)
endif()
if(SILOFLOW_TSAN)
  if(SILOFLOW_SANITIZE)
    message(FATAL_ERROR "SILOFLOW_TSAN and SILOFLOW_SANITIZE cannot be combined; use two build folders")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
pkg_check_modules(PLPLOT IMPORTED_TARGET plplot)
pkg_check_modules(GEOS IMPORTED_TARGET geos)
pkg_check_modules(CMOCKA IMPORTED_TARGET cmocka)
find_library(MATH_LIBRARY m REQUIRED)

set(SILOFLOW_HAVE_BOX2D OFF)
if(SILOFLOW_WITH_BOX2D)
  pkg_check_modules(BOX2D IMPORTED_TARGET box2d)
  if(BOX2D_FOUND)
    enable_language(CXX)
    set(CMAKE_CXX_STANDARD 17)
    set(CMAKE_CXX_STANDARD_REQUIRED ON)
    set(SILOFLOW_HAVE_BOX2D ON)
  endif()
endif()
message(STATUS "siloflow: Box2D reference engine: ${SILOFLOW_HAVE_BOX2D}")

include_directories(${PROJECT_SOURCE_DIR}/include)

# sf_layer(NAME [LIBS...]): a static library of every .c file in the current folder.
function(sf_layer name)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
  add_library(${name} STATIC ${srcs})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC ${ARGN} ${MATH_LIBRARY})
endfunction()

# Layers, each depending only on those listed before it.
add_subdirectory(src/base)      # sf_base: status codes, version and source revision
add_subdirectory(src/engine)    # sf_engine: contact solvers (native, box2d)
add_subdirectory(src/analysis)  # sf_analysis: statistics and fits on plain arrays
add_subdirectory(src/silo)      # sf_silo: geometry, grains, protocol, exits
add_subdirectory(src/measure)   # sf_measure: flow rate, fields, profiles (observers)
add_subdirectory(src/io)        # sf_io: atomic files, JSON, CSV, snapshots, plots
add_subdirectory(src/figures)   # sf_figures: curves, field maps, images (PLplot, cairo)
add_subdirectory(src/config)    # sf_config: INI configuration
add_subdirectory(src/run)       # sf_run: one discharge from a configuration to its output folder
add_subdirectory(src/study)     # sf_study: sweeps of many runs, tables, Slurm job arrays
add_subdirectory(src/paper)     # sf_paper: the paper's studies, figures, Table I, report
add_subdirectory(src/cli)       # siloflow: the command-line program
add_subdirectory(bench)         # siloflow-bench
if(SILOFLOW_FUZZ)
  add_subdirectory(fuzz)        # libFuzzer targets of the configuration and study parsers
endif()

enable_testing()
if(CMOCKA_FOUND)
  add_subdirectory(tests)
else()
  message(WARNING "cmocka not found: tests are not built (apt-get install libcmocka-dev)")
endif()
