# core: units, geometry types, errors, atomic outputs, hashing, progress interface,
# parallel loops (TBB with ThreadSanitizer annotations).
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/core/version.h @ONLY)
# The source hash in every provenance stamp (core/provenance.h): the modules whose code
# decides what caches, rasters and datasets hold, so that an artefact written by a build
# of other sources is refused rather than silently reused. Hashed at build time.
set(hashed_dirs engine/core engine/terrain engine/raycast engine/propagation engine/coverage engine/relay
    learning/dataset)
set(hashed_files "")
foreach(dir IN LISTS hashed_dirs)
  file(GLOB_RECURSE found CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}
       ${PROJECT_SOURCE_DIR}/${dir}/*.cpp ${PROJECT_SOURCE_DIR}/${dir}/*.h ${PROJECT_SOURCE_DIR}/${dir}/*.in
       ${PROJECT_SOURCE_DIR}/${dir}/*.csv)
  list(APPEND hashed_files ${found})
endforeach()
list(SORT hashed_files)
list(JOIN hashed_files "\n" hashed_text)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/source_hash_inputs.txt CONTENT "${hashed_text}\n")
list(TRANSFORM hashed_files PREPEND ${PROJECT_SOURCE_DIR}/ OUTPUT_VARIABLE hashed_paths)
set(source_hash_h ${CMAKE_CURRENT_BINARY_DIR}/generated/core/source_hash.h)
add_custom_command(
  OUTPUT ${source_hash_h}
  COMMAND ${CMAKE_COMMAND} -DLIST=${CMAKE_CURRENT_BINARY_DIR}/source_hash_inputs.txt -DROOT=${PROJECT_SOURCE_DIR}
          -DOUT=${source_hash_h} -P ${PROJECT_SOURCE_DIR}/cmake/SourceHash.cmake
  DEPENDS ${hashed_paths} ${CMAKE_CURRENT_BINARY_DIR}/source_hash_inputs.txt ${PROJECT_SOURCE_DIR}/cmake/SourceHash.cmake
  COMMENT "Hashing the sources that decide caches and datasets"
  VERBATIM)
skyrelay_add_library(core PUBLIC_DEPS TBB::tbb tomlplusplus::tomlplusplus PRIVATE_DEPS OpenSSL::Crypto nlohmann_json::nlohmann_json)
target_include_directories(skyrelay_core PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_sources(skyrelay_core PRIVATE ${source_hash_h})
