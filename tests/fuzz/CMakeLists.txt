# libFuzzer harnesses (tests/fuzz/README.md): -DLUGREFIT_FUZZ=ON with
# CC=clang CXX=clang++.  The library is built again, statically, with the
# fuzzer's coverage instrumentation and ASan + UBSan, so that its code is
# what the fuzzer explores.
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "LUGREFIT_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
endif()
set(LF_FUZZ_SAN -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
                -fno-omit-frame-pointer -g)
file(GLOB_RECURSE LF_FUZZ_LIB_SOURCES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/lib/*/*.c ${PROJECT_SOURCE_DIR}/lib/*/*.cc)
list(FILTER LF_FUZZ_LIB_SOURCES EXCLUDE REGEX "/include/")
add_library(lugrefit_fuzzlib STATIC ${LF_FUZZ_LIB_SOURCES})
target_compile_options(lugrefit_fuzzlib PRIVATE -fsanitize=fuzzer-no-link ${LF_FUZZ_SAN}
                       $<$<COMPILE_LANGUAGE:CXX>:-fno-sanitize=vptr,function>)
target_compile_definitions(lugrefit_fuzzlib PRIVATE LUGREFIT_VERSION="${PROJECT_VERSION}"
                           _POSIX_C_SOURCE=200809L)
target_include_directories(lugrefit_fuzzlib PUBLIC ${PROJECT_SOURCE_DIR}/lib/include
                           PRIVATE ${PROJECT_SOURCE_DIR}/lib)
target_link_libraries(lugrefit_fuzzlib PUBLIC lugrefit_libcsv PkgConfig::GSL PkgConfig::JANSSON
                      PkgConfig::NLOPT PkgConfig::PLPLOT OpenMP::OpenMP_C Ceres::ceres
                      ${LIBM} ${CMAKE_DL_LIBS})
set_source_files_properties(${PROJECT_SOURCE_DIR}/lib/replay/kernel.c
  ${PROJECT_SOURCE_DIR}/lib/replay/generic.c
  PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-fno-trapping-math")
foreach(h csv params model replay ground)
  add_executable(fuzz_${h} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${h}.c)
  target_compile_options(fuzz_${h} PRIVATE -fsanitize=fuzzer ${LF_FUZZ_SAN})
  target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer ${LF_FUZZ_SAN})
  target_compile_definitions(fuzz_${h} PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(fuzz_${h} PRIVATE lugrefit_fuzzlib)
  set_target_properties(fuzz_${h} PROPERTIES LINKER_LANGUAGE CXX
                        RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()
