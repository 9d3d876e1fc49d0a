add_executable(settle_bench settle_bench.cpp)
target_link_libraries(settle_bench PRIVATE recoat::engine recoat_flags OpenMP::OpenMP_CXX)
