# One spec in, one result folder out: the job shared by `recoat run` and the server's workers.
add_library(recoat_pipeline src/run_spec.cpp src/settled_bed_folder.cpp src/run_errors.cpp)
add_library(recoat::pipeline ALIAS recoat_pipeline)
target_include_directories(recoat_pipeline PUBLIC include)
target_link_libraries(recoat_pipeline PUBLIC recoat::spec PRIVATE recoat::io recoat::common recoat_flags)
