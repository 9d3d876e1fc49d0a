# recoat-server: the HTTP job service (cpp-httplib, SQLite). The only part that uses httplib.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)

file(GLOB RECOAT_SCHEMA_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/schemas/*.json)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_files.cpp)
add_custom_command(OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUT=${embedded} -DOPENAPI=${CMAKE_CURRENT_SOURCE_DIR}/openapi.json
          -DSCHEMA_DIR=${PROJECT_SOURCE_DIR}/schemas -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json ${RECOAT_SCHEMA_FILES}
  COMMENT "Embedding schemas and the OpenAPI document" VERBATIM)

# The queue, workers and store, free of HTTP.
add_library(recoat_service STATIC src/job_store.cpp src/job_service.cpp src/log.cpp src/run_errors.cpp
  src/local_executor.cpp src/slurm_executor.cpp src/command.cpp)
target_include_directories(recoat_service PUBLIC src)
target_link_libraries(recoat_service PUBLIC recoat::pipeline recoat::common SQLite::SQLite3 Threads::Threads PRIVATE recoat_flags)

add_executable(recoat-server src/main.cpp src/http_api.cpp src/connections.cpp ${embedded})
target_include_directories(recoat-server PRIVATE src)
target_compile_definitions(recoat-server PRIVATE RECOAT_VERSION="${PROJECT_VERSION}")
target_link_libraries(recoat-server PRIVATE recoat_service PkgConfig::HTTPLIB recoat_flags)
install(TARGETS recoat-server RUNTIME DESTINATION bin)
