# tapcell: the `lmp` executable (Debian's LIGGGHTS 3.8 plus the project's styles)
# and the C++ unit tests of the styles' pure logic.
cmake_minimum_required(VERSION 3.16)
project(tapcell CXX)

set(CMAKE_CXX_STANDARD 11)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(MPI REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

find_path(LIGGGHTS_INCLUDE_DIR lammps.h PATH_SUFFIXES liggghts REQUIRED
          HINTS /usr/include)
find_library(LIGGGHTS_LIBRARY liggghts REQUIRED)

# The physics and bookkeeping of the styles, without LIGGGHTS: unit-tested alone.
add_library(tapcell_core STATIC
  fix_tap/tap_logic.cpp
  compute_config/config_geometry.cpp
  compute_config/config_settings.cpp
  liggghts_src/style_arguments.cpp
  liggghts_src/restart_record.cpp
  lmp_driver/cell_checks.cpp
  lmp_driver/stepped_wall.cpp)
target_include_directories(tapcell_core PUBLIC fix_tap compute_config liggghts_src lmp_driver)

# The decks' variables by kind (run, physics, cell), one list that tapcell reads too:
# compiled into check_cell as cell_variables.inc.
set(CELL_VARIABLES ${CMAKE_CURRENT_SOURCE_DIR}/analysis/tapcell/data/cell_variables.txt)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CELL_VARIABLES})
file(STRINGS ${CELL_VARIABLES} cell_variable_lines REGEX "^(run|physics|cell) ")
set(cell_variables_inc "// Written by CMake from analysis/tapcell/data/cell_variables.txt.\n")
foreach(kind run physics cell)
  set(names "")
  foreach(line IN LISTS cell_variable_lines)
    if(line MATCHES "^${kind} (.*)$")
      string(REPLACE " " "\", \"" names "${CMAKE_MATCH_1}")
    endif()
  endforeach()
  if(names STREQUAL "")
    message(FATAL_ERROR "${CELL_VARIABLES}: no line of kind ${kind}")
  endif()
  string(SUBSTRING ${kind} 0 1 first)
  string(TOUPPER ${first} first)
  string(SUBSTRING ${kind} 1 -1 rest)
  string(APPEND cell_variables_inc
         "const char *const k${first}${rest}Variables[] = {\"${names}\"};\n")
endforeach()
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/generated/cell_variables.inc.new "${cell_variables_inc}")
configure_file(${CMAKE_CURRENT_BINARY_DIR}/generated/cell_variables.inc.new
               ${CMAKE_CURRENT_BINARY_DIR}/generated/cell_variables.inc COPYONLY)
target_include_directories(tapcell_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(tapcell_core PUBLIC Eigen3::Eigen)
set_target_properties(tapcell_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The build's floors, each including only from the floors below it:
#   liggghts_src/    helpers the styles use: arguments, restart records, private access
#                    and rank-0 errors;
#   fix_tap/, compute_config/   the styles, each a glue file and its logic;
#   lmp_driver/      the lmp executable: main, the style table, and the commands
#                    check_cell (cell_checks) and stepwall (stepped_wall), each
#                    command_X.cpp the LIGGGHTS command of its logic file.
add_executable(lmp
  lmp_driver/main.cpp
  lmp_driver/tapcell_styles.cpp
  lmp_driver/command_check_cell.cpp
  lmp_driver/command_stepwall.cpp
  liggghts_src/private_access.cpp
  liggghts_src/rank_zero_error.cpp
  fix_tap/fix_tap.cpp
  compute_config/compute_configgroups.cpp)
target_include_directories(lmp PRIVATE lmp_driver liggghts_src ${LIGGGHTS_INCLUDE_DIR})
# Never define SUPERQUADRIC_ACTIVE_FLAG or NONSPHERICAL_ACTIVE_FLAG: the Debian
# library was built without them and they change class layouts.
target_link_libraries(lmp PRIVATE tapcell_core ${LIGGGHTS_LIBRARY} MPI::MPI_CXX)
install(TARGETS lmp RUNTIME DESTINATION bin)

option(TAPCELL_TESTS "Build the C++ unit tests (GoogleTest)" ON)
if(TAPCELL_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
  foreach(name test_tap_logic test_config_geometry test_cell_checks test_restart_record test_stepped_wall)
    add_executable(${name} tests/cpp/${name}.cpp)
    target_link_libraries(${name} PRIVATE tapcell_core GTest::gtest_main)
    gtest_discover_tests(${name})
  endforeach()
endif()
