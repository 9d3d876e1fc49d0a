# JSON <-> engine: spec parsing with field-path errors, results as JSON.
find_package(nlohmann_json 3.10 REQUIRED)
add_library(recoat_spec src/spec_json.cpp src/json_document.cpp)
add_library(recoat::spec ALIAS recoat_spec)
target_include_directories(recoat_spec PUBLIC include)
target_link_libraries(recoat_spec PUBLIC recoat::engine nlohmann_json::nlohmann_json PRIVATE recoat_flags)
