# The middleware seam: neutral message structs generated from idl/, the
# neutral pub/sub API (mosaic_bridge), and one backend library per DDS vendor,
# loaded at run time (libmosaic_bridge_cyclonedds.so, libmosaic_bridge_fastdds.so).

# Debian's ROS/DDS tooling wants Debian's own interpreter, never a venv or pyenv.
set(MOSAIC_PYTHON /usr/bin/python3 CACHE FILEPATH "Python used by the code generators")
set(MOSAIC_IDL_DIR ${PROJECT_SOURCE_DIR}/idl/msg)
file(GLOB MOSAIC_IDL_FILES CONFIGURE_DEPENDS ${MOSAIC_IDL_DIR}/*.idl)
set(MOSAIC_CODEGEN ${CMAKE_CURRENT_SOURCE_DIR}/codegen/mosaic_idl.py)
set(GEN ${CMAKE_CURRENT_BINARY_DIR}/generated)

set(MOSAIC_MSG_NAMES)
foreach(idl ${MOSAIC_IDL_FILES})
  get_filename_component(n ${idl} NAME_WE)
  list(APPEND MOSAIC_MSG_NAMES ${n})
endforeach()

# Neutral structs.
set(NEUTRAL_HEADERS ${GEN}/neutral/mosaic/msg/all.hpp)
foreach(n ${MOSAIC_MSG_NAMES})
  list(APPEND NEUTRAL_HEADERS ${GEN}/neutral/mosaic/msg/${n}.hpp)
endforeach()
add_custom_command(OUTPUT ${NEUTRAL_HEADERS}
  COMMAND ${MOSAIC_PYTHON} ${MOSAIC_CODEGEN} neutral --out ${GEN}/neutral ${MOSAIC_IDL_FILES}
  DEPENDS ${MOSAIC_IDL_FILES} ${MOSAIC_CODEGEN}
  COMMENT "Generating neutral message structs from idl/")
# The topic table (idl/topics.yaml) as mosaic/topics.hpp: the C++ constants
# mosaic::topics::<id>; the Python tools and the README read the same file.
set(MOSAIC_TABLES ${CMAKE_CURRENT_SOURCE_DIR}/codegen/mosaic_tables.py)
set(MOSAIC_TOPICS_HEADER ${GEN}/neutral/mosaic/topics.hpp)
add_custom_command(OUTPUT ${MOSAIC_TOPICS_HEADER}
  COMMAND ${MOSAIC_PYTHON} ${MOSAIC_TABLES} topics ${PROJECT_SOURCE_DIR}/idl/topics.yaml --source idl/topics.yaml
          --out ${GEN}/neutral --types ${MOSAIC_MSG_NAMES}
  DEPENDS ${PROJECT_SOURCE_DIR}/idl/topics.yaml ${MOSAIC_TABLES} ${MOSAIC_IDL_FILES}
  COMMENT "Generating mosaic/topics.hpp from idl/topics.yaml")
add_custom_target(mosaic_msgs_neutral DEPENDS ${NEUTRAL_HEADERS} ${MOSAIC_TOPICS_HEADER})

add_library(mosaic_bridge SHARED src/node.cpp src/qos.cpp src/security.cpp)  # shared: one IntraProcess per process
add_dependencies(mosaic_bridge mosaic_msgs_neutral)
target_include_directories(mosaic_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${GEN}/neutral)
target_link_libraries(mosaic_bridge PUBLIC Threads::Threads ${CMAKE_DL_LIBS})

# Cyclone DDS backend: idlc on the DDS form of each message.
if(MOSAIC_WITH_CYCLONEDDS)
  find_package(CycloneDDS REQUIRED)
  find_program(MOSAIC_IDLC idlc REQUIRED)
  set(CY ${GEN}/cyclonedds)
  set(CY_IDL)
  set(CY_SRC ${CY}/cyclone_types.cpp)
  foreach(n ${MOSAIC_MSG_NAMES})
    list(APPEND CY_IDL ${CY}/${n}.idl)
    list(APPEND CY_SRC ${CY}/${n}.c)
  endforeach()
  add_custom_command(OUTPUT ${CY_IDL} ${CY}/cyclone_types.cpp
    COMMAND ${MOSAIC_PYTHON} ${MOSAIC_CODEGEN} cyclone --out ${CY} ${MOSAIC_IDL_FILES}
    DEPENDS ${MOSAIC_IDL_FILES} ${MOSAIC_CODEGEN}
    COMMENT "Generating DDS-form IDL and Cyclone converters")
  foreach(n ${MOSAIC_MSG_NAMES})
    add_custom_command(OUTPUT ${CY}/${n}.c ${CY}/${n}.h
      COMMAND ${MOSAIC_IDLC} -Wno-implicit-extensibility -o ${CY} ${CY}/${n}.idl
      DEPENDS ${CY}/${n}.idl
      COMMENT "idlc ${n}.idl")
  endforeach()
  enable_language(C)
  add_library(mosaic_bridge_cyclonedds MODULE cyclonedds/cyclone_backend.cpp ${CY_SRC})
  target_include_directories(mosaic_bridge_cyclonedds PRIVATE ${CY} ${CMAKE_CURRENT_SOURCE_DIR}/cyclonedds)
  target_link_libraries(mosaic_bridge_cyclonedds PRIVATE mosaic_bridge CycloneDDS::ddsc)
  add_dependencies(mosaic_bridge_cyclonedds mosaic_msgs_neutral)
endif()

# Fast DDS backend: fastddsgen -typeros2 names the types the ROS 2 way.
if(MOSAIC_WITH_FASTDDS)
  find_package(fastcdr REQUIRED)
  find_package(fastrtps REQUIRED)
  find_program(FASTDDSGEN fastddsgen REQUIRED)
  set(FD ${GEN}/fastdds)
  set(FD_SRC ${FD}/fastdds_types.cpp)
  foreach(n ${MOSAIC_MSG_NAMES})
    set(outs ${FD}/${n}.cxx ${FD}/${n}.h ${FD}/${n}PubSubTypes.cxx ${FD}/${n}PubSubTypes.h
             ${FD}/${n}TypeObject.cxx ${FD}/${n}TypeObject.h)
    add_custom_command(OUTPUT ${outs}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${FD}
      COMMAND ${FASTDDSGEN} -typeros2 -typeobject -replace -d ${FD} ${MOSAIC_IDL_DIR}/${n}.idl > ${FD}/${n}.log 2>&1
      DEPENDS ${MOSAIC_IDL_DIR}/${n}.idl
      COMMENT "fastddsgen ${n}.idl")
    list(APPEND FD_SRC ${FD}/${n}.cxx ${FD}/${n}PubSubTypes.cxx ${FD}/${n}TypeObject.cxx)
  endforeach()
  add_custom_command(OUTPUT ${FD}/fastdds_types.cpp
    COMMAND ${MOSAIC_PYTHON} ${MOSAIC_CODEGEN} fastdds --out ${FD} ${MOSAIC_IDL_FILES}
    DEPENDS ${MOSAIC_IDL_FILES} ${MOSAIC_CODEGEN}
    COMMENT "Generating Fast DDS converters")
  add_library(mosaic_bridge_fastdds MODULE fastdds/fastdds_backend.cpp ${FD_SRC})
  target_include_directories(mosaic_bridge_fastdds PRIVATE ${FD} ${CMAKE_CURRENT_SOURCE_DIR}/fastdds)
  target_compile_options(mosaic_bridge_fastdds PRIVATE -Wno-unused-variable -Wno-deprecated-declarations)
  target_link_libraries(mosaic_bridge_fastdds PRIVATE mosaic_bridge fastrtps fastcdr)
  add_dependencies(mosaic_bridge_fastdds mosaic_msgs_neutral)
endif()

add_executable(mosaic_dds_probe tools/mosaic_dds_probe.cpp)
target_link_libraries(mosaic_dds_probe PRIVATE mosaic_bridge)

# One sample's wire bytes outside a participant (fuzz/wire.hpp), with the
# backends' own generated type support: the decoders the fuzz targets drive
# (tests/fuzz, a clang build with MOSAIC_FUZZ=ON only).
if(MOSAIC_FUZZ)
  add_library(mosaic_bridge_wire STATIC fuzz/wire.cpp)
  target_include_directories(mosaic_bridge_wire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/fuzz ${GEN}/neutral)
  add_dependencies(mosaic_bridge_wire mosaic_msgs_neutral)
  if(MOSAIC_WITH_CYCLONEDDS)
    target_sources(mosaic_bridge_wire PRIVATE fuzz/wire_cyclonedds.cpp ${CY_SRC})
    target_include_directories(mosaic_bridge_wire PRIVATE ${CY} ${CMAKE_CURRENT_SOURCE_DIR}/cyclonedds)
    target_compile_definitions(mosaic_bridge_wire PRIVATE MOSAIC_WIRE_CYCLONEDDS)
    target_link_libraries(mosaic_bridge_wire PRIVATE CycloneDDS::ddsc)
  endif()
  if(MOSAIC_WITH_FASTDDS)
    target_sources(mosaic_bridge_wire PRIVATE fuzz/wire_fastdds.cpp ${FD_SRC})
    # fastddsgen's sources with clang 14 in C++20: Fast CDR's Endianness
    # comparisons turn ambiguous against TypesBase.h's reversed operator==.
    list(FILTER FD_SRC INCLUDE REGEX "[.]cxx$")
    set_source_files_properties(${FD_SRC} PROPERTIES COMPILE_OPTIONS -std=c++17)
    target_include_directories(mosaic_bridge_wire PRIVATE ${FD} ${CMAKE_CURRENT_SOURCE_DIR}/fastdds)
    target_compile_definitions(mosaic_bridge_wire PRIVATE MOSAIC_WIRE_FASTDDS)
    target_compile_options(mosaic_bridge_wire PRIVATE -Wno-unused-variable -Wno-deprecated-declarations)
    target_link_libraries(mosaic_bridge_wire PRIVATE fastrtps fastcdr)
  endif()
endif()
