add_library(recoat_engine
  src/simulation.cpp
  src/simulation_state.cpp
  src/forces.cpp
  src/reference_forces.cpp
  src/validation.cpp
  src/powder.cpp
  src/neighbors/neighbor_search.cpp
  src/metrics/layer_metrics.cpp
  src/metrics/sphere_box.cpp
  src/process/layout.cpp
  src/process/stages.cpp
  src/process/recoating_spec.cpp
  src/process/recoating.cpp
  src/process/settled_bed.cpp
  src/process/packing.cpp
  src/custom_run.cpp
)
add_library(recoat::engine ALIAS recoat_engine)
target_include_directories(recoat_engine PUBLIC include PRIVATE src)
target_link_libraries(recoat_engine PUBLIC Eigen3::Eigen PRIVATE OpenMP::OpenMP_CXX recoat_flags)
target_compile_definitions(recoat_engine PUBLIC RECOAT_VERSION="${PROJECT_VERSION}")

# A checkpoint is continued only by the engine that wrote it (bit for bit the same run): its
# sources' hash goes into every checkpoint. Only the file that writes and checks it sees the
# definition, so an engine change recompiles that file alone; the build re-hashes whenever a
# source changes.
file(GLOB_RECURSE recoat_engine_sources CONFIGURE_DEPENDS src/*.cpp src/*.hpp include/*.hpp)
list(SORT recoat_engine_sources)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${recoat_engine_sources})
set(recoat_engine_text "")
foreach(f IN LISTS recoat_engine_sources)
  file(READ ${f} recoat_source_text)
  string(APPEND recoat_engine_text "${recoat_source_text}")
endforeach()
string(SHA256 recoat_engine_hash "${recoat_engine_text}")
set_source_files_properties(src/process/recoating.cpp PROPERTIES
  COMPILE_DEFINITIONS RECOAT_ENGINE_SOURCE_HASH="${recoat_engine_hash}")
