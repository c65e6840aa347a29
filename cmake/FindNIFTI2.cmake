# Finds libnifti2 + libznz (Debian: libnifti2-dev) and defines NIFTI2::nifti2.
#
# Why not find_package(NIFTI CONFIG)? Debian 12's NIFTIConfig.cmake points its imported targets
# at /usr/lib/libznz.so.3.0.0 while the library lives in the multiarch folder, so configuring
# fails. This module finds the same files the ordinary way.
find_path(NIFTI2_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti)
find_library(NIFTI2_LIBRARY nifti2)
find_library(NIFTI2_ZNZ_LIBRARY znz)

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(NIFTI2 REQUIRED_VARS NIFTI2_LIBRARY NIFTI2_ZNZ_LIBRARY NIFTI2_INCLUDE_DIR)

if(NIFTI2_FOUND AND NOT TARGET NIFTI2::nifti2)
  find_package(ZLIB REQUIRED)
  add_library(NIFTI2::znz UNKNOWN IMPORTED)
  set_target_properties(NIFTI2::znz PROPERTIES IMPORTED_LOCATION "${NIFTI2_ZNZ_LIBRARY}"
                        INTERFACE_INCLUDE_DIRECTORIES "${NIFTI2_INCLUDE_DIR}"
                        INTERFACE_LINK_LIBRARIES ZLIB::ZLIB)
  add_library(NIFTI2::nifti2 UNKNOWN IMPORTED)
  set_target_properties(NIFTI2::nifti2 PROPERTIES IMPORTED_LOCATION "${NIFTI2_LIBRARY}"
                        INTERFACE_INCLUDE_DIRECTORIES "${NIFTI2_INCLUDE_DIR}"
                        INTERFACE_LINK_LIBRARIES "NIFTI2::znz;m")
endif()
mark_as_advanced(NIFTI2_INCLUDE_DIR NIFTI2_LIBRARY NIFTI2_ZNZ_LIBRARY)
