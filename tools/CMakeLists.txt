file(GLOB LF_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_executable(lugrefit_cli ${LF_TOOL_SOURCES})
set_target_properties(lugrefit_cli PROPERTIES OUTPUT_NAME lugrefit
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_compile_definitions(lugrefit_cli PRIVATE _POSIX_C_SOURCE=200809L _DEFAULT_SOURCE
  LUGREFIT_SRC_DATADIR="${PROJECT_SOURCE_DIR}/datasets"
  LUGREFIT_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/lugrefit/datasets")
target_link_libraries(lugrefit_cli PRIVATE lugrefit lugrefit_warnings m)
add_dependencies(lugrefit_cli lugrefit_modules) # loaded by the library on first use
install(TARGETS lugrefit_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/datasets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/lugrefit/datasets
        FILES_MATCHING PATTERN "*.csv" PATTERN "*.json" PATTERN "*.md")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/fits/ DESTINATION ${CMAKE_INSTALL_DATADIR}/lugrefit/fits
        FILES_MATCHING PATTERN "*.json" PATTERN "*.md")
