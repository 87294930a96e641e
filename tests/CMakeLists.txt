pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)

# One cmocka program per module: tests/test_<module>.c
file(GLOB LF_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
foreach(src ${LF_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/support/testutil.c)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support
                             ${PROJECT_SOURCE_DIR}/lib)
  target_compile_definitions(${name} PRIVATE _POSIX_C_SOURCE=200809L
    LF_TEST_SRCDIR="${PROJECT_SOURCE_DIR}"
    LF_TEST_BINDIR="${CMAKE_BINARY_DIR}")
  target_link_libraries(${name} PRIVATE lugrefit PkgConfig::CMOCKA PkgConfig::GSL m)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")
endforeach()

# End-to-end tests of the program: tests/cli/*.sh, run with the binary path.
file(GLOB LF_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
list(FILTER LF_CLI_TESTS EXCLUDE REGEX "/plugin\\.sh$") # needs the plugin: below
list(FILTER LF_CLI_TESTS EXCLUDE REGEX "/export\\.sh$") # needs the drivers: below
foreach(script ${LF_CLI_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME cli_${name}
           COMMAND bash ${script} $<TARGET_FILE:lugrefit_cli> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/cli-work/${name})
endforeach()

# The worked plugin example (tests/plugin/README.md): a MODULE that uses only
# the public header; lf_registry_add is resolved from the program loading it.
add_library(lf_plugin_ripple MODULE ${CMAKE_CURRENT_SOURCE_DIR}/plugin/ripple.c)
target_include_directories(lf_plugin_ripple PRIVATE ${PROJECT_SOURCE_DIR}/lib/include)
target_link_libraries(lf_plugin_ripple PRIVATE lugrefit_warnings)
set_target_properties(lf_plugin_ripple PROPERTIES PREFIX "" OUTPUT_NAME ripple
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/plugin)
add_test(NAME cli_plugin
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/plugin.sh $<TARGET_FILE:lugrefit_cli>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli-work/plugin
                 $<TARGET_FILE:lf_plugin_ripple> $<TARGET_FILE:lugrefit>)

# lugrefit export (issue 10): the suite's FMI 2.0 host and the OpenSees
# stand-in driver (tests/export/); export.sh builds and runs every export.
add_executable(lf_fmi_host ${CMAKE_CURRENT_SOURCE_DIR}/export/fmi_host.c)
target_include_directories(lf_fmi_host PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/export
                           ${PROJECT_SOURCE_DIR}/lib/device/export)
target_link_libraries(lf_fmi_host PRIVATE ${CMAKE_DL_LIBS} m)
add_executable(lf_opensees_driver ${CMAKE_CURRENT_SOURCE_DIR}/export/opensees_driver.cpp)
target_include_directories(lf_opensees_driver PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/export
                           ${CMAKE_CURRENT_SOURCE_DIR}/export/opensees-standin)
target_link_libraries(lf_opensees_driver PRIVATE ${CMAKE_DL_LIBS})
# like an OpenSees built with -DCMAKE_ENABLE_EXPORTS=ON: the plugin resolves
# ops_Dt, opserrPtr and the input functions from the executable
set_target_properties(lf_opensees_driver PROPERTIES ENABLE_EXPORTS ON)
add_test(NAME cli_export
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/export.sh $<TARGET_FILE:lugrefit_cli>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli-work/export
                 $<TARGET_FILE:lf_fmi_host> $<TARGET_FILE:lf_opensees_driver>)
