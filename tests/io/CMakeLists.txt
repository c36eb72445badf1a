set(MP_IO_TESTS)
foreach(source npy_test.cpp npz_test.cpp npz_fuzz_test.cpp dataset_file_test.cpp state_dict_test.cpp
               table_test.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${source})
    list(APPEND MP_IO_TESTS ${source})
  endif()
endforeach()
if(MP_IO_TESTS)
  mp_test(io SOURCES ${MP_IO_TESTS} DEPS mp::io mp_hdf5)  # mp_hdf5: fixtures written with the HDF5 C API
endif()
