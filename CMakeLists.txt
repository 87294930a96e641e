cmake_minimum_required(VERSION 3.18)
project(lugrefit VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LUGREFIT_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(LUGREFIT_WERROR "Treat warnings as errors" OFF)
option(LUGREFIT_TESTS "Build the test suite" ON)
option(LUGREFIT_FUZZ "Build the libFuzzer harnesses of tests/fuzz (needs CC=clang)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(lugrefit_deps)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

set(LF_WARNINGS -Wall -Wextra -Wshadow -Wconversion -Wno-sign-conversion
                -Wstrict-prototypes -Wmissing-prototypes -Wpointer-arith)
if(LUGREFIT_WERROR)
  list(APPEND LF_WARNINGS -Werror)
endif()
add_library(lugrefit_warnings INTERFACE)
target_compile_options(lugrefit_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:C>:${LF_WARNINGS}>
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)
if(LUGREFIT_SANITIZE)
  # float-cast-overflow is not part of "undefined" in every compiler: named.
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
  # The C++ checks (vptr, function) need the C++ sanitizer runtime in every
  # C program linking the library: left out for the one C++ file.
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fno-sanitize=vptr,function>)
  if(CMAKE_C_COMPILER_ID MATCHES "Clang")
    # clang links its sanitizer runtime statically into executables only;
    # the shared runtime lets liblugrefit.so carry it (plugins, the
    # install test's consumer), found through an rpath.
    execute_process(COMMAND ${CMAKE_C_COMPILER} -print-runtime-dir
                    OUTPUT_VARIABLE LF_SAN_RUNTIME_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
    add_link_options(-shared-libsan "LINKER:-rpath,${LF_SAN_RUNTIME_DIR}")
  endif()
endif()

# Linking the project's shared objects: -z defs (every symbol a library uses
# is resolved at its link, so nothing is left to fail at run time),
# --as-needed (no DT_NEEDED on a library none of whose symbols it uses), -O1
# (the linker optimises the dynamic symbol hash tables).
set(LF_LINK_OPTIONS -Wl,-z,defs -Wl,--as-needed -Wl,-O1)
if(LUGREFIT_SANITIZE)
  set(LF_LINK_OPTIONS -Wl,--as-needed -Wl,-O1) # the sanitizer runtimes resolve at run time
endif()

add_subdirectory(lib)
add_subdirectory(tools)

if(LUGREFIT_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

include(CMakePackageConfigHelpers)
write_basic_package_version_file(
  ${CMAKE_CURRENT_BINARY_DIR}/lugrefitConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
configure_package_config_file(cmake/lugrefitConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/lugrefitConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lugrefit)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/lugrefitConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/lugrefitConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lugrefit)
install(EXPORT lugrefitTargets NAMESPACE lugrefit::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lugrefit)
