# File formats: npy/npz, the HDF5 dataset, PyTorch state dicts, small tables.
set(MP_IO_SOURCES)
foreach(source npy.cpp npz.cpp detail/zip.cpp dataset_file.cpp state_dict.cpp detail/pickle.cpp
               table.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${source})
    list(APPEND MP_IO_SOURCES ${source})
  endif()
endforeach()
if(MP_IO_SOURCES)
  mp_library(io SOURCES ${MP_IO_SOURCES} DEPS mp::core PRIVATE_DEPS PkgConfig::LIBZIP mp_hdf5)
endif()
