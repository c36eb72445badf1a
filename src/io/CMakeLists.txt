# File formats: npy/npz, the HDF5 dataset, PyTorch state dicts, small tables.
# zlib: dataset_writer.cpp compresses HDF5 chunks itself (on worker threads) for H5Dwrite_chunk.
find_package(ZLIB REQUIRED)
mp_library(io
           SOURCES npy.cpp npz.cpp detail/zip.cpp detail/hdf5.cpp detail/dataset_fields.cpp
                   dataset_writer.cpp dataset_reader.cpp state_dict.cpp detail/pickle.cpp
                   detail/torch_zip.cpp pt_dataset.cpp
                   table.cpp archive.cpp
           DEPS mp::core
           PRIVATE_DEPS PkgConfig::LIBZIP mp_hdf5 ZLIB::ZLIB)
