# Evaluation: metrics, evaluation over datasets × device combos, reports and plots (method.md §10).
if(TARGET mp_infer)
  mp_library(eval SOURCES metrics.cpp evaluate.cpp report.cpp DEPS mp::infer)
else()
  # infer not built (MP_SKIP_LIBS or not present yet): the metrics alone.
  mp_library(eval SOURCES metrics.cpp DEPS mp::body)
endif()
