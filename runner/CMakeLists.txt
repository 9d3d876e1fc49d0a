add_executable(recoat main.cpp)
target_link_libraries(recoat PRIVATE recoat::pipeline recoat::io recoat::common recoat_flags)
target_compile_definitions(recoat PRIVATE RECOAT_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_layer.py"
                                          RECOAT_RENDER_SCRIPT="${PROJECT_SOURCE_DIR}/tools/render.sh")
install(TARGETS recoat RUNTIME DESTINATION bin)
