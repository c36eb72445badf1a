# File formats: npy/npz, the HDF5 dataset, PyTorch state dicts, small tables.
set(MP_IO_SOURCES)
foreach(source npy.cpp npz.cpp detail/zip.cpp dataset_file.cpp state_dict.cpp detail/pickle.cpp
               table.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${source})
    list(APPEND MP_IO_SOURCES ${source})
  endif()
endforeach()
# zlib: dataset_file.cpp compresses HDF5 chunks itself (on worker threads) for H5Dwrite_chunk.
find_package(ZLIB REQUIRED)
if(MP_IO_SOURCES)
  mp_library(io SOURCES ${MP_IO_SOURCES} DEPS mp::core PRIVATE_DEPS PkgConfig::LIBZIP mp_hdf5 ZLIB::ZLIB)
endif()
