add_executable(settle_bench settle_bench.cpp)
target_link_libraries(settle_bench PRIVATE recoat::engine recoat_flags OpenMP::OpenMP_CXX)

add_executable(timestep_accuracy timestep_accuracy.cpp)
target_link_libraries(timestep_accuracy PRIVATE recoat::engine recoat_flags)
