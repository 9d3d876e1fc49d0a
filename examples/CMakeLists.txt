add_executable(recoat-settle-demo settle_demo.cpp)
target_link_libraries(recoat-settle-demo PRIVATE recoat::engine recoat_flags)
