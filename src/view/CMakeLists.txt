# The browser viewer and the HTML evaluation report; page sources and pinned npm packages: web/.
find_package(nlohmann_json 3 REQUIRED)
mp_library(view SOURCES viewer.cpp view_job.cpp html_report.cpp detail/three_bundle.cpp
           DEPS mp::eval PRIVATE_DEPS nlohmann_json::nlohmann_json)
