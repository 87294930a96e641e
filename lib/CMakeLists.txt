file(GLOB_RECURSE LF_LIB_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*/*.c ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cc)
list(FILTER LF_LIB_SOURCES EXCLUDE REGEX "/include/")
list(FILTER LF_LIB_SOURCES EXCLUDE REGEX "/device/export/") # templates, embedded below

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
target_link_libraries(lugrefit PRIVATE
  $<BUILD_INTERFACE:lugrefit_warnings>
  $<BUILD_INTERFACE:lugrefit_libcsv>
  PkgConfig::GSL PkgConfig::JANSSON PkgConfig::NLOPT PkgConfig::PLPLOT
  OpenMP::OpenMP_C Ceres::ceres PkgConfig::LAPACKE)
target_link_libraries(lugrefit PUBLIC ${LIBM} ${CMAKE_DL_LIBS})

install(TARGETS lugrefit EXPORT lugrefitTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/lugrefit DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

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
