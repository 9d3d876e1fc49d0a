# Result files: HDF5 with XDMF sidecars for ParaView.
find_package(HDF5 REQUIRED COMPONENTS C)
add_library(recoat_io src/result_file.cpp src/particles_csv.cpp)
add_library(recoat::io ALIAS recoat_io)
target_include_directories(recoat_io PUBLIC include)
target_link_libraries(recoat_io PUBLIC recoat::engine PRIVATE recoat::common hdf5::hdf5 recoat_flags)
