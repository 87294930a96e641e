# The program is two parts (tools/lugrefit.c, tools/cli.c):
#  - lugrefit, the launcher: links libc alone and answers --help and
#    --version by itself;
#  - liblugrefit-cli, the commands library (every cmd_*.c and common.c),
#    loaded by the launcher with dlopen when a command runs, found through
#    the launcher's RUNPATH; it links liblugrefit.
file(GLOB LF_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
list(REMOVE_ITEM LF_TOOL_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/lugrefit.c)

add_library(lugrefit_commands SHARED ${LF_TOOL_SOURCES})
set_target_properties(lugrefit_commands PROPERTIES OUTPUT_NAME lugrefit-cli
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  C_VISIBILITY_PRESET hidden INSTALL_RPATH "$ORIGIN")
target_compile_definitions(lugrefit_commands PRIVATE _POSIX_C_SOURCE=200809L _DEFAULT_SOURCE
  LUGREFIT_VERSION="${PROJECT_VERSION}"
  LUGREFIT_SRC_DATADIR="${PROJECT_SOURCE_DIR}/datasets"
  LUGREFIT_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/lugrefit/datasets")
target_link_libraries(lugrefit_commands PRIVATE lugrefit lugrefit_warnings m)
target_link_options(lugrefit_commands PRIVATE ${LF_LINK_OPTIONS})
add_dependencies(lugrefit_commands lugrefit_modules) # loaded by the library on first use
install(TARGETS lugrefit_commands LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} NAMELINK_SKIP)

add_executable(lugrefit_cli ${CMAKE_CURRENT_SOURCE_DIR}/lugrefit.c)
set_target_properties(lugrefit_cli PROPERTIES OUTPUT_NAME lugrefit
  BUILD_RPATH "${CMAKE_LIBRARY_OUTPUT_DIRECTORY}"
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_compile_definitions(lugrefit_cli PRIVATE
  LUGREFIT_VERSION="${PROJECT_VERSION}"
  LF_CLI_SONAME="liblugrefit-cli.so.${PROJECT_VERSION_MAJOR}")
target_link_libraries(lugrefit_cli PRIVATE lugrefit_warnings ${CMAKE_DL_LIBS})
target_link_options(lugrefit_cli PRIVATE -Wl,--as-needed -Wl,-O1)
if(LUGREFIT_SANITIZE AND OpenMP_C_FOUND)
  # LeakSanitizer cannot stop the OpenMP runtime's threads at exit when that
  # runtime came in by dlopen (with the commands library): its tracer faults.
  # A sanitizer build's launcher therefore loads the runtime at start-up;
  # a normal build's launcher links libc alone.
  # (one linker argument, so that CMake cannot move the library out of the
  # --no-as-needed stretch)
  foreach(lib ${OpenMP_C_LIBRARIES})
    if(lib MATCHES "\\.so$")
      target_link_libraries(lugrefit_cli PRIVATE "-Wl,--no-as-needed,${lib},--as-needed")
    endif()
  endforeach()
endif()
add_dependencies(lugrefit_cli lugrefit_commands)
install(TARGETS lugrefit_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/datasets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/lugrefit/datasets
        FILES_MATCHING PATTERN "*.csv" PATTERN "*.json" PATTERN "*.md")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/fits/ DESTINATION ${CMAKE_INSTALL_DATADIR}/lugrefit/fits
        FILES_MATCHING PATTERN "*.json" PATTERN "*.md")

# MPI: a module the program loads under mpirun (tools/mpi/lugrefit_mpi.h),
# built when CMake finds MPI; without it the program still runs (rank 0
# alone) and never maps libmpi.
set(LUGREFIT_MPI AUTO CACHE STRING "Build the MPI module: AUTO (when MPI is found), ON, OFF")
set_property(CACHE LUGREFIT_MPI PROPERTY STRINGS AUTO ON OFF)
if(NOT LUGREFIT_MPI STREQUAL "OFF")
  if(LUGREFIT_MPI STREQUAL "ON")
    find_package(MPI REQUIRED COMPONENTS C)
  else()
    find_package(MPI QUIET COMPONENTS C)
  endif()
endif()
if(MPI_C_FOUND)
  add_library(lugrefit_mpi MODULE ${CMAKE_CURRENT_SOURCE_DIR}/mpi/lugrefit_mpi.c)
  set_target_properties(lugrefit_mpi PROPERTIES PREFIX ""
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
  target_link_libraries(lugrefit_mpi PRIVATE MPI::MPI_C)
  install(TARGETS lugrefit_mpi LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/lugrefit)
  find_program(LUGREFIT_MPIEXEC NAMES mpirun mpiexec HINTS ${MPIEXEC_EXECUTABLE})
  message(STATUS "lugrefit: MPI module on (${MPI_C_LIBRARIES})")
else()
  message(STATUS "lugrefit: no MPI found: the MPI module is not built")
endif()
# fit --batch runs its tests in parallel (the library already loads libgomp);
# the commands library, not the launcher, which links libc alone
target_link_libraries(lugrefit_commands PRIVATE OpenMP::OpenMP_C)
