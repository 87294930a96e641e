# The dependencies (Debian packages; see .ci/install-deps).
find_package(PkgConfig REQUIRED)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
find_package(OpenMP REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)
find_package(Ceres REQUIRED)

# libcsv ships no pkg-config file.
find_path(LIBCSV_INCLUDE_DIR csv.h REQUIRED)
find_library(LIBCSV_LIBRARY NAMES csv REQUIRED)
add_library(lugrefit_libcsv INTERFACE)
target_include_directories(lugrefit_libcsv INTERFACE ${LIBCSV_INCLUDE_DIR})
target_link_libraries(lugrefit_libcsv INTERFACE ${LIBCSV_LIBRARY})

find_library(LIBM m)

# LAPACKE: ordered Schur (Riccati), generalised eigenproblems, solves of
# the building simulation (liblapacke-dev).
pkg_check_modules(LAPACKE REQUIRED IMPORTED_TARGET lapacke)

# GSL and libcsv linked into liblugrefit itself (their Debian archives are
# position-independent; their symbols are kept local to the library with
# --exclude-libs in lib/CMakeLists.txt): two large shared objects fewer to
# map at every start (26 of the 130 page faults of `lugrefit --help`).
# GSL's CBLAS stays shared (libgslcblas.a is not position-independent).  The price:
# a GSL or libcsv update needs lugrefit rebuilt (as Ceres, which Debian
# ships as libceres.a only, always did).  Falls back to the shared
# libraries when the archives are missing or with -DLUGREFIT_STATIC_DEPS=OFF.
option(LUGREFIT_STATIC_DEPS "Link GSL and libcsv into liblugrefit (hidden)" ON)
add_library(lugrefit_gsl INTERFACE)
target_include_directories(lugrefit_gsl INTERFACE ${GSL_INCLUDE_DIRS})
if(LUGREFIT_STATIC_DEPS)
  find_library(LF_GSL_ARCHIVE NAMES libgsl.a)
  find_library(LF_CSV_ARCHIVE NAMES libcsv.a)
endif()
find_library(LF_GSLCBLAS_LIBRARY NAMES gslcblas)
if(LUGREFIT_STATIC_DEPS AND LF_GSL_ARCHIVE AND LF_CSV_ARCHIVE AND LF_GSLCBLAS_LIBRARY)
  target_link_libraries(lugrefit_gsl INTERFACE ${LF_GSL_ARCHIVE} ${LF_GSLCBLAS_LIBRARY} ${LIBM})
  set_property(TARGET lugrefit_libcsv PROPERTY INTERFACE_LINK_LIBRARIES ${LF_CSV_ARCHIVE})
  set(LF_STATIC_DEPS_LINK -Wl,--exclude-libs,libgsl.a:libcsv.a)
  message(STATUS "lugrefit: GSL and libcsv linked into the library")
else()
  target_link_libraries(lugrefit_gsl INTERFACE PkgConfig::GSL)
  set(LF_STATIC_DEPS_LINK "")
endif()

