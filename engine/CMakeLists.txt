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
