file(GLOB_RECURSE LF_LIB_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*/*.c ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cc)
list(FILTER LF_LIB_SOURCES EXCLUDE REGEX "/include/")
list(FILTER LF_LIB_SOURCES EXCLUDE REGEX "/device/export/") # templates, embedded below
# The modules' sources (core/module.h): not part of the library itself.
list(FILTER LF_LIB_SOURCES EXCLUDE REGEX "/(fit/ceres\\.cc|fit/nlopt\\.c|[a-z]+/[a-z]+_module\\.c)$")

add_library(lugrefit SHARED ${LF_LIB_SOURCES})
set_target_properties(lugrefit PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  C_VISIBILITY_PRESET default)
target_compile_definitions(lugrefit PRIVATE LUGREFIT_VERSION="${PROJECT_VERSION}"
                           _POSIX_C_SOURCE=200809L)
target_include_directories(lugrefit PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(lugrefit PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# PLplot's and LAPACKE's headers only: their code is in the modules below.
target_include_directories(lugrefit SYSTEM PRIVATE
  $<TARGET_PROPERTY:PkgConfig::PLPLOT,INTERFACE_INCLUDE_DIRECTORIES>
  $<TARGET_PROPERTY:PkgConfig::LAPACKE,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(lugrefit PRIVATE
  $<BUILD_INTERFACE:lugrefit_warnings>
  $<BUILD_INTERFACE:lugrefit_libcsv>
  $<BUILD_INTERFACE:lugrefit_gsl> PkgConfig::JANSSON OpenMP::OpenMP_C Threads::Threads)
target_link_libraries(lugrefit PUBLIC ${LIBM} ${CMAKE_DL_LIBS})
target_link_options(lugrefit PRIVATE ${LF_LINK_OPTIONS} ${LF_STATIC_DEPS_LINK})

install(TARGETS lugrefit EXPORT lugrefitTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/lugrefit DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# ---- The modules (core/module.h): the heavy dependencies, each loaded by
# the library on first use from lugrefit/ beside the library's own file
# (the build tree's lib/lugrefit/, the install's LIBDIR/lugrefit/).  Hidden
# visibility, and static archives' symbols kept local (Ceres is libceres.a):
# a module exports its lf_module_table alone, so its calls bind inside it
# with no symbol look-ups at load.
add_custom_target(lugrefit_modules)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/module.map "{ global: lf_module_table; local: *; };\n")
function(lf_module name)
  cmake_parse_arguments(M "" "" "SOURCES;LIBS" ${ARGN})
  set(t lugrefit_mod_${name})
  add_library(${t} MODULE ${M_SOURCES})
  set_target_properties(${t} PROPERTIES PREFIX "" OUTPUT_NAME lugrefit-${name}
    C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_LIBRARY_OUTPUT_DIRECTORY}/lugrefit
    INSTALL_RPATH "$ORIGIN/.." LINK_DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/module.map)
  target_compile_definitions(${t} PRIVATE LUGREFIT_VERSION="${PROJECT_VERSION}"
                             _POSIX_C_SOURCE=200809L)
  target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                             ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${t} PRIVATE lugrefit_warnings ${M_LIBS})
  target_link_options(${t} PRIVATE ${LF_LINK_OPTIONS} -Wl,--exclude-libs,ALL
                      -Wl,--version-script=${CMAKE_CURRENT_BINARY_DIR}/module.map)
  add_dependencies(lugrefit_modules ${t})
  install(TARGETS ${t} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/lugrefit)
endfunction()
lf_module(ceres SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fit/ceres.cc LIBS lugrefit Ceres::ceres)
lf_module(nlopt SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fit/nlopt.c LIBS lugrefit PkgConfig::NLOPT ${LIBM})
lf_module(plplot SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/report/plplot_module.c LIBS PkgConfig::PLPLOT)
lf_module(lapack SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/building/lapack_module.c LIBS PkgConfig::LAPACKE)

# The replay kernel is the hot loop: let the compiler vectorise its
# preparation pass (it is written branch-free for that).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/replay/kernel.c ${CMAKE_CURRENT_SOURCE_DIR}/replay/smooth.c
  ${CMAKE_CURRENT_SOURCE_DIR}/replay/generic.c
  PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-fno-trapping-math")

# ---- lugrefit export (issue 10): the FMU's binary and the code templates,
# embedded into the library as byte arrays (device/export/embed.cmake).
# The FMU binary is the step (device/export/lfx.h) behind the FMI 2.0 C
# interface; it links nothing but libm (not liblugrefit), and no sanitizer.
add_library(lf_fmu_runtime MODULE ${CMAKE_CURRENT_SOURCE_DIR}/device/export/fmu_runtime.c)
set_target_properties(lf_fmu_runtime PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden
  COMPILE_OPTIONS "-O2;-std=c99" LINK_OPTIONS "" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(lf_fmu_runtime PRIVATE ${LIBM})
set(LF_EMBED_TEMPLATES
  ${CMAKE_CURRENT_SOURCE_DIR}/device/export/lfx.h
  ${CMAKE_CURRENT_SOURCE_DIR}/device/export/lf_fmi2.h
  ${CMAKE_CURRENT_SOURCE_DIR}/device/export/fmu_runtime.c
  ${CMAKE_CURRENT_SOURCE_DIR}/device/export/LuGre.cpp.in
  ${CMAKE_CURRENT_SOURCE_DIR}/device/export/lugre.m.in)
string(REPLACE ";" "|" LF_EMBED_ARG "${LF_EMBED_TEMPLATES}")
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/export_embed.c
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/export_embed.c
          "-DFILES=${LF_EMBED_ARG}|$<TARGET_FILE:lf_fmu_runtime>"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/device/export/embed.cmake
  DEPENDS ${LF_EMBED_TEMPLATES} lf_fmu_runtime ${CMAKE_CURRENT_SOURCE_DIR}/device/export/embed.cmake
  VERBATIM)
target_sources(lugrefit PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/export_embed.c)
