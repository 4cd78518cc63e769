# The SUMO adapter: the boundary (interface, RoadPath) and three backends, libtraci and
# traci-batched (socket) and libsumo (in-process). Only src/libtraci_simulation.cpp and
# src/libsumo_simulation.cpp include SUMO's client headers; each flavour needs its own
# translation unit (libtraci.h is libsumo.h with LIBTRACI defined, behind #pragma once). The
# libsumo backend is a module of its own, libmergemu_libsumo.so in the build's lib folder,
# opened only when that backend is chosen (src/libsumo_loader.cpp): loading libsumocpp.so costs
# a process about a quarter of a second.
find_path(MERGEMU_LIBSUMO_INCLUDE_DIR libsumo/libtraci.h
  DOC "Directory holding libsumo/libtraci.h (Debian's sumo package: /usr/include)")
find_library(MERGEMU_TRACICPP_LIBRARY tracicpp)
find_library(MERGEMU_SUMOCPP_LIBRARY sumocpp)
if(NOT MERGEMU_LIBSUMO_INCLUDE_DIR OR NOT MERGEMU_TRACICPP_LIBRARY OR NOT MERGEMU_SUMOCPP_LIBRARY)
  message(FATAL_ERROR "SUMO's C++ client libraries were not found (libsumo/libtraci.h, "
    "libtracicpp.so, libsumocpp.so): install Debian's sumo package (setup.sh does).")
endif()

add_library(mergemu_sumo
  src/options.cpp
  src/road_path.cpp
  src/scenario_files.cpp
  src/factory.cpp
  src/process.cpp
  src/libtraci_simulation.cpp
  src/libsumo_loader.cpp
  src/traci_wire.cpp
  src/traci_socket.cpp
  src/traci_handshake.cpp
  src/traci_batched_simulation.cpp)
target_include_directories(mergemu_sumo PUBLIC include PRIVATE src)
target_include_directories(mergemu_sumo SYSTEM PRIVATE ${MERGEMU_LIBSUMO_INCLUDE_DIR})
target_link_libraries(mergemu_sumo
  PUBLIC mergemu_common
  PRIVATE ${MERGEMU_TRACICPP_LIBRARY} ${CMAKE_DL_LIBS} Boost::headers
  Threads::Threads mergemu_model
  mergemu_warnings)

# options.cpp builds the sumo command line for both sides (a copy in each, no shared state), with
# the field error and number formatting of mergemu_common it uses (stateless too).
add_library(mergemu_libsumo MODULE src/libsumo_simulation.cpp src/options.cpp
  ../common/src/field_error.cpp ../common/src/number.cpp)
target_include_directories(mergemu_libsumo PRIVATE include src
  $<TARGET_PROPERTY:mergemu_model,INTERFACE_INCLUDE_DIRECTORIES>
  $<TARGET_PROPERTY:mergemu_common,INTERFACE_INCLUDE_DIRECTORIES>)
target_include_directories(mergemu_libsumo SYSTEM PRIVATE ${MERGEMU_LIBSUMO_INCLUDE_DIR})
target_link_libraries(mergemu_libsumo PRIVATE ${MERGEMU_SUMOCPP_LIBRARY} Eigen3::Eigen
  mergemu_warnings)
if(NOT MERGEMU_FUZZ)  # Sanitizer builds leave their runtime's symbols to the program.
  target_link_options(mergemu_libsumo PRIVATE -Wl,--no-undefined)
endif()
set_target_properties(mergemu_libsumo PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${MERGEMU_MODULE_DIR} CXX_VISIBILITY_PRESET hidden)
add_dependencies(mergemu_sumo mergemu_libsumo)

# A scripted stand-in for SUMO, for unit tests of the loop's logic only; not part of the daemon.
add_library(mergemu_sumo_testing testing/src/fake_simulation.cpp)
target_include_directories(mergemu_sumo_testing PUBLIC testing/include)
target_link_libraries(mergemu_sumo_testing PUBLIC mergemu_sumo PRIVATE mergemu_warnings)
