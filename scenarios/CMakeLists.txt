# Scenarios: hand-drawn plain XML in the source tree; netconvert builds each network into
# ${CMAKE_BINARY_DIR}/scenarios/<name>/ next to copies of the .sumocfg and the demand, so that
# `sumo -c <build>/scenarios/<name>/<name>.sumocfg` runs as it is.
find_program(MERGEMU_NETCONVERT netconvert)
if(NOT MERGEMU_NETCONVERT)
  message(FATAL_ERROR "netconvert was not found on PATH: install Debian's sumo package "
    "(setup.sh does); it builds the scenario networks.")
endif()
# SUMO's tools look up their XML schemas and type maps under SUMO_HOME.
find_path(MERGEMU_SUMO_HOME data/xsd/net_file.xsd HINTS ENV SUMO_HOME PATHS /usr/share/sumo
  NO_DEFAULT_PATH)

set(MERGEMU_SCENARIO_DIR ${CMAKE_CURRENT_BINARY_DIR} CACHE INTERNAL
  "Where the built scenarios are: <dir>/<name>/<name>.sumocfg")

add_custom_target(mergemu_scenarios ALL)

# mergemu_scenario(NAME): <NAME>/<NAME>.{netccfg,nod.xml,edg.xml,rou.xml,sumocfg}.
function(mergemu_scenario name)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/${name})
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${name})
  set(env)
  if(MERGEMU_SUMO_HOME)
    set(env ${CMAKE_COMMAND} -E env SUMO_HOME=${MERGEMU_SUMO_HOME})
  endif()
  file(GLOB inputs CONFIGURE_DEPENDS ${src}/*.xml ${src}/*.netccfg ${src}/*.sumocfg)
  add_custom_command(
    OUTPUT ${out}/${name}.net.xml ${out}/${name}.sumocfg ${out}/${name}.rou.xml
    COMMAND ${CMAKE_COMMAND} -E make_directory ${out}
    COMMAND ${env} ${MERGEMU_NETCONVERT} -c ${src}/${name}.netccfg
            --output-file ${out}/${name}.net.xml
    COMMAND ${CMAKE_COMMAND} -E copy ${src}/${name}.sumocfg ${src}/${name}.rou.xml ${out}
    DEPENDS ${inputs}
    COMMENT "netconvert: scenario ${name}"
    VERBATIM)
  add_custom_target(mergemu_scenario_${name} DEPENDS ${out}/${name}.net.xml
    ${out}/${name}.sumocfg ${out}/${name}.rou.xml)
  add_dependencies(mergemu_scenarios mergemu_scenario_${name})
endfunction()

mergemu_scenario(bronx_river_parkway)
mergemu_scenario(generic_onramp)
mergemu_scenario(curved_left_onramp)
