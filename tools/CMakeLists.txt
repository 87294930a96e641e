file(GLOB LF_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_executable(lugrefit_cli ${LF_TOOL_SOURCES})
set_target_properties(lugrefit_cli PROPERTIES OUTPUT_NAME lugrefit
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_compile_definitions(lugrefit_cli PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(lugrefit_cli PRIVATE lugrefit lugrefit_warnings m)
install(TARGETS lugrefit_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
