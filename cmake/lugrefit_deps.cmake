# The dependencies (Debian packages; see .ci/install-deps).
find_package(PkgConfig REQUIRED)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
find_package(OpenMP REQUIRED COMPONENTS C)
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
