# recoat-client: the job service from a shell; HTTP only (no engine code).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(nlohmann_json 3.10 REQUIRED)
add_executable(recoat-client src/main.cpp src/service_client.cpp)
target_link_libraries(recoat-client PRIVATE recoat::common PkgConfig::HTTPLIB nlohmann_json::nlohmann_json recoat_flags)
install(TARGETS recoat-client RUNTIME DESTINATION bin)
