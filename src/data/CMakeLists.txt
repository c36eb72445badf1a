set(MP_DATA_SOURCES
    amass.cpp
    device_combo.cpp
    import_common.cpp
    import_dip.cpp
    import_imuposer.cpp
    import_pt.cpp
    import_totalcapture.cpp
    open_dataset.cpp
    sensor_set.cpp
    synthesis.cpp
    synthesize_dataset.cpp
    training_data.cpp)
mp_library(data SOURCES ${MP_DATA_SOURCES} DEPS mp::body)
