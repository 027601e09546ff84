# FindSLICOT: Debian's libslicot-dev (SLICOT 5.0, the Fortran library behind MATLAB's and
# python-control's Riccati and pole-placement routines). Defines the imported target SLICOT::SLICOT.
# libslicot.so links its own BLAS, LAPACK and gfortran runtime.
find_library(SLICOT_LIBRARY NAMES slicot)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(SLICOT REQUIRED_VARS SLICOT_LIBRARY)
if(SLICOT_FOUND AND NOT TARGET SLICOT::SLICOT)
  add_library(SLICOT::SLICOT UNKNOWN IMPORTED)
  set_target_properties(SLICOT::SLICOT PROPERTIES IMPORTED_LOCATION "${SLICOT_LIBRARY}")
endif()
