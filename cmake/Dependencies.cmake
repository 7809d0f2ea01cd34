# Libraries without CMake config files in Debian bookworm.

# libmrcal ships neither a CMake nor a pkg-config file.
find_path(MRCAL_INCLUDE_DIR mrcal/mrcal.h PATHS /usr/include REQUIRED)
find_library(MRCAL_LIBRARY NAMES mrcal REQUIRED)
add_library(mrcal::mrcal UNKNOWN IMPORTED)
set_target_properties(mrcal::mrcal PROPERTIES IMPORTED_LOCATION ${MRCAL_LIBRARY}
                      INTERFACE_INCLUDE_DIRECTORIES ${MRCAL_INCLUDE_DIR})

find_path(APRILTAG_INCLUDE_DIR apriltag/apriltag.h REQUIRED)
find_library(APRILTAG_LIBRARY NAMES apriltag REQUIRED)
add_library(apriltag::apriltag UNKNOWN IMPORTED)
set_target_properties(apriltag::apriltag PROPERTIES IMPORTED_LOCATION ${APRILTAG_LIBRARY}
                      INTERFACE_INCLUDE_DIRECTORIES "${APRILTAG_INCLUDE_DIR};${APRILTAG_INCLUDE_DIR}/apriltag")

# Debian's /usr/bin/python3 has python3-mrcal, numpy and matplotlib; a pyenv python3 first on
# PATH does not, so the path is fixed rather than searched.
set(STEREOCAL_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with mrcal, numpy, matplotlib")

# GeographicLib's FindGeographicLib.cmake lives outside CMake's search path on Debian.
find_library(GEOGRAPHICLIB_LIBRARY NAMES GeographicLib REQUIRED)
add_library(GeographicLib::GeographicLib UNKNOWN IMPORTED)
set_target_properties(GeographicLib::GeographicLib PROPERTIES IMPORTED_LOCATION ${GEOGRAPHICLIB_LIBRARY})
