mp_test(data
        SOURCES amass_test.cpp
                import_common_test.cpp
                import_dip_test.cpp
                import_imuposer_test.cpp
                import_pt_test.cpp
                import_totalcapture_test.cpp
                open_dataset_test.cpp
                synthesis_test.cpp
                synthesize_dataset_test.cpp
                training_data_test.cpp
        DEPS mp::data)
