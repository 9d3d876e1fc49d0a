add_executable(recoat main.cpp)
target_link_libraries(recoat PRIVATE recoat::spec recoat::io recoat_flags)
