mp_test(infer
  SOURCES translation_test.cpp offline_test.cpp streaming_test.cpp kernel_test.cpp model_test.cpp
          output_formats_test.cpp imu_csv_test.cpp infer_job_test.cpp
  DEPS mp::infer)
