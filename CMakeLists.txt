cmake_minimum_required(VERSION 3.25)
# C is enabled because CMake's FindHDF5 needs it.
project(caldera VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CALDERA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CALDERA_BUILD_TESTS "Build the test suite" ON)
option(CALDERA_BUILD_BENCH "Build the benchmarks" ON)
# The soil sweep works on eight neighbours at once; with -march=native they fill one AVX-512
# register or two AVX2 ones instead of four SSE2 ones. The results are the same bits either way (the lane
# count is fixed in the code and FMA contraction is off), but a native binary runs only on CPUs
# with the build machine's instruction set: turn this off to build on a cluster's login node
# for compute nodes of another generation.
option(CALDERA_NATIVE "Compile for the build machine's CPU (-march=native)" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(SQLite3 REQUIRED)

# The catalogue's migrations, db/NNN_*.sql, embedded as string literals in file-name order.
file(GLOB CALDERA_MIGRATIONS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/db/[0-9][0-9][0-9]_*.sql)
list(SORT CALDERA_MIGRATIONS)
set(CALDERA_MIGRATIONS_INC "")
foreach(migration ${CALDERA_MIGRATIONS})
  file(READ ${migration} sql)
  get_filename_component(name ${migration} NAME)
  string(APPEND CALDERA_MIGRATIONS_INC "{\"${name}\", R\"caldera_sql(${sql})caldera_sql\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${migration})
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_BINARY_DIR}/generated/caldera_migrations.inc CONTENT "${CALDERA_MIGRATIONS_INC}" @ONLY)

# Bitwise reproducibility: never fuse a*b+c into an FMA behind our back, whatever -march says.
# -Wno-restrict: GCC 12 reports std::string concatenation as an overlapping memcpy at -O2 and
# above (GCC bug 105651, a false positive in char_traits::copy). -Wno-psabi: the notes on how a
# 32-byte vector argument is passed without AVX concern only inline functions inside one file.
set(CALDERA_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wno-restrict -Wno-psabi)
set(CALDERA_FP_FLAGS -ffp-contract=off -fno-fast-math)

if(CALDERA_NATIVE)
  add_compile_options(-march=native)
endif()

if(CALDERA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

file(GLOB_RECURSE CALDERA_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
list(FILTER CALDERA_LIB_SOURCES EXCLUDE REGEX ".*/src/cli/main\\.cpp$")

add_custom_target(caldera_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${CMAKE_BINARY_DIR}/generated/build_info.inc
          -P ${PROJECT_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/build_info.inc
  COMMENT "Recording the git commit")

add_library(caldera_lib STATIC ${CALDERA_LIB_SOURCES})
add_dependencies(caldera_lib caldera_build_info)
target_include_directories(caldera_lib PUBLIC ${PROJECT_SOURCE_DIR}/src PRIVATE ${CMAKE_BINARY_DIR}/generated)
target_compile_options(caldera_lib PRIVATE ${CALDERA_WARNINGS} PUBLIC ${CALDERA_FP_FLAGS})
target_compile_definitions(caldera_lib PUBLIC CALDERA_VERSION="${PROJECT_VERSION}"
                                              CALDERA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                       PRIVATE CALDERA_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
                                               CALDERA_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
target_link_libraries(caldera_lib PUBLIC OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus
                                         CLI11::CLI11 nlohmann_json::nlohmann_json HDF5::HDF5 SQLite::SQLite3)

add_executable(caldera src/cli/main.cpp)
target_compile_options(caldera PRIVATE ${CALDERA_WARNINGS})
target_link_libraries(caldera PRIVATE caldera_lib)

if(CALDERA_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB_RECURSE CALDERA_TEST_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/*_test.cpp)
  add_executable(caldera_tests ${CALDERA_TEST_SOURCES})
  target_compile_options(caldera_tests PRIVATE ${CALDERA_WARNINGS})
  target_link_libraries(caldera_tests PRIVATE caldera_lib GTest::gtest GTest::gtest_main)
  target_include_directories(caldera_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(caldera_tests PRIVATE
      CALDERA_BINARY="$<TARGET_FILE:caldera>" CALDERA_WORKFLOWS="${PROJECT_SOURCE_DIR}/workflows"
      CALDERA_TABLES="${PROJECT_SOURCE_DIR}/analysis/tables")
  add_dependencies(caldera_tests caldera)
  # Passive OpenMP waiting keeps a test fast even when another process holds a core.
  gtest_discover_tests(caldera_tests DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
  # The theta-psi figure scripts (Debian's /usr/bin/python3 with h5py, numpy and matplotlib,
  # which scripts/setup.sh installs) against a catalogue of one short run.
  add_test(NAME AnalysisScripts.ThetaPsiScriptsReadARun
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/analysis/theta_scripts.sh $<TARGET_FILE:caldera>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(AnalysisScripts.ThetaPsiScriptsReadARun
                       PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
  add_test(NAME AnalysisScripts.SeriesScriptsReadTheirSeries
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/analysis/series_scripts.sh $<TARGET_FILE:caldera>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(AnalysisScripts.SeriesScriptsReadTheirSeries
                       PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
  add_test(NAME AnalysisScripts.BadInputIsRefusedAndWritesNothing
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/analysis/bad_input.sh $<TARGET_FILE:caldera>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(AnalysisScripts.BadInputIsRefusedAndWritesNothing PROPERTIES TIMEOUT 300)
endif()

if(CALDERA_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(caldera_bench bench/step_bench.cpp)
  target_compile_options(caldera_bench PRIVATE ${CALDERA_WARNINGS})
  target_link_libraries(caldera_bench PRIVATE caldera_lib benchmark::benchmark)
  target_compile_definitions(caldera_bench PRIVATE CALDERA_WORKFLOWS="${PROJECT_SOURCE_DIR}/workflows")
  add_executable(caldera_catalog_bench bench/catalog_bench.cpp)
  target_compile_options(caldera_catalog_bench PRIVATE ${CALDERA_WARNINGS})
  target_link_libraries(caldera_catalog_bench PRIVATE caldera_lib benchmark::benchmark)
endif()
