# Finds OpenCV's core and imgproc modules when no OpenCVConfig.cmake is installed
# (Debian's per-module -dev packages ship headers and libraries but no CMake config).
#
# Defines the imported targets opencv_core and opencv_imgproc, matching the names
# that OpenCVConfig.cmake would export, so the rest of the build does not care
# which way OpenCV was found.

find_path(OpenCVModules_INCLUDE_DIR
  NAMES opencv2/core.hpp
  PATH_SUFFIXES opencv4)

foreach(_module core imgproc)
  find_library(OpenCVModules_${_module}_LIBRARY NAMES opencv_${_module})
endforeach()

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(OpenCVModules
  REQUIRED_VARS OpenCVModules_INCLUDE_DIR OpenCVModules_core_LIBRARY
                OpenCVModules_imgproc_LIBRARY)

if(OpenCVModules_FOUND)
  foreach(_module core imgproc)
    if(NOT TARGET opencv_${_module})
      add_library(opencv_${_module} UNKNOWN IMPORTED)
      set_target_properties(opencv_${_module} PROPERTIES
        IMPORTED_LOCATION "${OpenCVModules_${_module}_LIBRARY}"
        INTERFACE_INCLUDE_DIRECTORIES "${OpenCVModules_INCLUDE_DIR}")
    endif()
  endforeach()
  set_property(TARGET opencv_imgproc APPEND PROPERTY INTERFACE_LINK_LIBRARIES opencv_core)
endif()
