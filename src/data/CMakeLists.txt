set(MP_DATA_SOURCES amass.cpp sensor_set.cpp synthesis.cpp synthesize_dataset.cpp device_combo.cpp
                    training_data.cpp synth_benchmark.cpp)
foreach(source motions.cpp import_common.cpp import_dip.cpp import_totalcapture.cpp import_imuposer.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${source})
    list(APPEND MP_DATA_SOURCES ${source})
  endif()
endforeach()
mp_library(data SOURCES ${MP_DATA_SOURCES} DEPS mp::body)
set_source_files_properties(import_common.cpp PROPERTIES COMPILE_DEFINITIONS MP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
